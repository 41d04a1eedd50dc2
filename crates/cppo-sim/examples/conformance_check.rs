//! Replays episode files and prints one conformance line per file (what the `cppo
//! conformance` subcommand prints); exit status 1 if any file fails or cannot be read.
//!
//! `cargo run --release -p cppo-sim --example conformance_check -- FILE...`

fn main() {
    let mut ok = true;
    for arg in std::env::args().skip(1) {
        match cppo_sim::conformance::check_episode_file(std::path::Path::new(&arg)) {
            Ok(report) => {
                ok &= report.passed;
                println!("{report}");
            }
            Err(e) => {
                ok = false;
                println!("{e}");
            }
        }
    }
    std::process::exit(if ok { 0 } else { 1 });
}
