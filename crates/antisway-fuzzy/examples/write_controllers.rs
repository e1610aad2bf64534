//! Regenerates `controllers/paper_fuzzy_pid*.fis` and `.fll` from the built-in definition:
//! `cargo run -p antisway-fuzzy --example write_controllers` (run from the repository root).
use antisway_fuzzy::paper::{fuzzy_pid, DkdTable};
use antisway_fuzzy::{fis, fll};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../controllers");
    std::fs::create_dir_all(&dir)?;
    for (dkd, stem) in [
        (DkdTable::AsPrinted, "paper_fuzzy_pid"),
        (DkdTable::Classic, "paper_fuzzy_pid_classic_dkd"),
    ] {
        let engine = fuzzy_pid(dkd);
        std::fs::write(dir.join(format!("{stem}.fis")), fis::to_string(&engine)?)?;
        std::fs::write(dir.join(format!("{stem}.fll")), fll::to_string(&engine)?)?;
        println!("wrote {stem}.fis and {stem}.fll");
    }
    Ok(())
}
