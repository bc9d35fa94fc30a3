//! Writes the generated seed corpus to `fuzz/corpus/TARGET/` (replacing the files of the same
//! names; inputs the fuzzer added by hand stay).

use std::path::Path;

fn main() -> std::io::Result<()> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("corpus");
    for (name, _) in pacflyer_fuzz::TARGETS {
        let dir = root.join(name);
        std::fs::create_dir_all(&dir)?;
        for (file, bytes) in pacflyer_fuzz::seeds::seeds(name) {
            std::fs::write(dir.join(&file), bytes)?;
            println!("{}/{file}", dir.display());
        }
    }
    Ok(())
}
