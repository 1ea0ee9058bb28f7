//! `teapot`: the app. `cargo run --release -- --help` lists the options.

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
    match bevy_sph_app::app(options).run() {
        bevy::app::AppExit::Success => std::process::ExitCode::SUCCESS,
        bevy::app::AppExit::Error(code) => std::process::ExitCode::from(code.get()),
    }
}
