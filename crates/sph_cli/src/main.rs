//! `sph`: headless runner (temporary minimal CLI).
use sph_cli::dambreak::{BUNDLED_SPEC, DamBreakSpec, RunOptions, run};
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let text = match args.get(1) {
        Some(p) => std::fs::read_to_string(p).unwrap(),
        None => BUNDLED_SPEC.to_string(),
    };
    let spec = DamBreakSpec::from_json(&text).unwrap();
    let method = std::env::var("METHOD").unwrap_or("DFSPH".into());
    let t_end = std::env::var("T_END").ok().and_then(|s| s.parse().ok());
    let r = run(
        &spec,
        &RunOptions {
            method,
            dt: None,
            t_end,
            progress_every: std::env::var("EVERY")
                .ok()
                .and_then(|s| s.parse().ok())
                .unwrap_or(50),
        },
    )
    .unwrap();
    println!("{r}");
}
