//! `scripts/setup.sh` as a user without root runs it: with everything installed it exits 0 and
//! never calls sudo (even with /usr/sbin off the PATH, where ldconfig lives); with something
//! missing and no way to install it, it fails and prints the exact command.

mod common;
use std::path::{Path, PathBuf};
use std::process::Command;

/// A folder of fake commands: `id` (a user, not root) and `sudo` (fails, leaving a mark).
fn fakes(dir: &Path) -> PathBuf {
    let bin = dir.join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    let script = |name: &str, body: &str| {
        let path = bin.join(name);
        std::fs::write(&path, format!("#!/bin/sh\n{body}\n")).unwrap();
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755)).unwrap();
    };
    script("id", "echo 1000");
    script("sudo", &format!("touch {}\nexit 1", dir.join("sudo-called").display()));
    script(
        "dpkg-query",
        // Reports libxcursor1 missing when FAKE_MISSING says so, else asks the real one.
        "for a; do last=$a; done\n[ \"$last\" = \"$FAKE_MISSING\" ] && { printf not-installed; exit 0; }\nexec /usr/bin/dpkg-query \"$@\"",
    );
    bin
}

fn setup(dir: &Path, missing: &str) -> std::process::Output {
    let cargo_bin = Path::new(env!("CARGO")).parent().unwrap().to_path_buf();
    let path = format!("{}:{}:/usr/bin:/bin", fakes(dir).display(), cargo_bin.display());
    Command::new(Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/setup.sh"))
        .env("PATH", path)
        .env("FAKE_MISSING", missing)
        .output()
        .expect("setup.sh runs")
}

#[test]
fn setup_as_a_user_with_everything_installed_never_calls_sudo() {
    if Command::new("dpkg-query").arg("--version").output().is_err() {
        return common::skip("not a Debian/Ubuntu machine");
    }
    let dir = tempfile::tempdir().unwrap();
    let out = setup(dir.path(), "");
    let log = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "{log}");
    assert!(log.contains("setup: ok"), "{log}");
    assert!(!dir.path().join("sudo-called").exists(), "sudo was called: {log}");
}

#[test]
fn setup_that_cannot_install_prints_the_exact_command() {
    if Command::new("dpkg-query").arg("--version").output().is_err() {
        return common::skip("not a Debian/Ubuntu machine");
    }
    let dir = tempfile::tempdir().unwrap();
    let out = setup(dir.path(), "libxcursor1");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{err}");
    assert!(dir.path().join("sudo-called").exists(), "a user installs through sudo");
    assert!(
        err.contains(
            "could not install; run: sudo apt-get update && sudo apt-get install -y --no-install-recommends libxcursor1"
        ),
        "{err}"
    );
}
