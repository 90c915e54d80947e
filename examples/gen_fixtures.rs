//! Writes the committed test fixtures from the synthetic walker:
//! `cargo run --example gen_fixtures`. A test checks the committed files
//! still equal what this writes.

use motionsmith::domain::{bvh, synth};

fn main() -> std::io::Result<()> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures");
    std::fs::create_dir_all(&dir)?;
    for (name, params) in synth::fixtures() {
        let clip = synth::walker(&params).map_err(std::io::Error::other)?;
        let path = dir.join(name);
        std::fs::write(&path, bvh::write(&clip))?;
        println!("wrote {} ({} frames)", path.display(), clip.frames);
    }
    Ok(())
}
