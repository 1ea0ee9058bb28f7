//! `teapot`: the app (or, with `--headless`, a measured run of one of its scenes).
//! `cargo run --release -- --help` lists the options.

fn main() -> std::process::ExitCode {
    let options = match bevy_sph_app::cli::parse(std::env::args().skip(1)) {
        Ok(o) => o,
        Err(bevy_sph_app::cli::CliError::Help) => {
            println!("{}", bevy_sph_app::cli::USAGE);
            return std::process::ExitCode::SUCCESS;
        }
        Err(e) => {
            eprintln!("{e}");
            return std::process::ExitCode::from(2);
        }
    };
    // a scene file that would be refused stops the app before it opens a window
    if let Some(path) = &options.scene_file
        && let Err(e) = bevy_sph_app::scenes::check_scene_file(path)
    {
        eprintln!("teapot: --scene-file: {e}");
        return std::process::ExitCode::from(2);
    }
    if options.headless {
        let seconds = options
            .seconds
            .unwrap_or(bevy_sph_app::cli::DEFAULT_HEADLESS_SECONDS);
        return match bevy_sph_app::headless::run(&options, seconds) {
            Ok(report) => match serde_json::to_string(&report) {
                Ok(line) => {
                    println!("{line}");
                    std::process::ExitCode::SUCCESS
                }
                Err(e) => {
                    eprintln!("teapot --headless: the report does not serialise: {e}");
                    std::process::ExitCode::FAILURE
                }
            },
            Err(e) => {
                eprintln!("{e}");
                std::process::ExitCode::FAILURE
            }
        };
    }
    match bevy_sph_app::app(options).run() {
        bevy::app::AppExit::Success => std::process::ExitCode::SUCCESS,
        bevy::app::AppExit::Error(code) => std::process::ExitCode::from(code.get()),
    }
}
