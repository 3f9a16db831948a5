//! The files a scene is read from: the file system natively; in the browser, which has none,
//! the files the page fetched and handed over before loading the scene ([`provide`]).

use std::io;
use std::path::Path;

#[cfg(not(target_arch = "wasm32"))]
pub fn read(path: &Path) -> io::Result<Vec<u8>> {
    std::fs::read(path)
}

#[cfg(not(target_arch = "wasm32"))]
pub fn is_file(path: &Path) -> bool {
    path.is_file()
}

#[cfg(target_arch = "wasm32")]
thread_local! {
    static PROVIDED: std::cell::RefCell<std::collections::HashMap<String, Vec<u8>>> = Default::default();
}

/// The key of `path` among the provided files: `/`-separated, without `./` steps.
#[cfg(target_arch = "wasm32")]
fn key(path: &Path) -> String {
    let text = path.to_string_lossy().replace('\\', "/");
    text.split('/')
        .filter(|part| !part.is_empty() && *part != ".")
        .collect::<Vec<_>>()
        .join("/")
}

/// Hands the loaders the file `path` (as the page fetched it).
#[cfg(target_arch = "wasm32")]
pub fn provide(path: &Path, bytes: Vec<u8>) {
    PROVIDED.with(|files| files.borrow_mut().insert(key(path), bytes));
}

#[cfg(target_arch = "wasm32")]
pub fn read(path: &Path) -> io::Result<Vec<u8>> {
    PROVIDED
        .with(|files| files.borrow().get(&key(path)).cloned())
        .ok_or_else(|| {
            io::Error::new(
                io::ErrorKind::NotFound,
                "not among the files the page fetched (a browser has no file system)",
            )
        })
}

#[cfg(target_arch = "wasm32")]
pub fn is_file(path: &Path) -> bool {
    PROVIDED.with(|files| files.borrow().contains_key(&key(path)))
}

pub fn read_to_string(path: &Path) -> io::Result<String> {
    String::from_utf8(read(path)?).map_err(|e| io::Error::new(io::ErrorKind::InvalidData, e))
}

/// Lets the provided files go (once their scene is loaded).
#[cfg(target_arch = "wasm32")]
pub fn forget_provided() {
    PROVIDED.with(|files| files.borrow_mut().clear());
}
