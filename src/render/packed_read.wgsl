// Read access to the packed A-buffers (the layout of packed.wgsl, read-only), for the trace;
// the entry storage (entries.rs) prepends this with the chunks' load_entry() and load_depth().

@group(1) @binding(2) var<storage, read> offsets: array<u32>;
