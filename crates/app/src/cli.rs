//! The command line: `teapot [--scene teapot|box] [--render surface|particles]
//! [--scene-file PATH] [--particles N]
//! [--solver S] [--backend cpu|gpu|auto] [--screenshot PATH --frames N] [--record DIR [--frames N]]
//! [--warmup-seconds S]
//! [--headless [--seconds S]]`.

use crate::scenes::SceneKind;
use bevy_sph::{Backend, FluidRenderMode, SolverKind};
use std::fmt;
use std::path::PathBuf;

/// What the command line asks for.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// The scene to open.
    pub scene: SceneKind,
    /// How the water is drawn at start (`--render surface|particles`; V switches).
    pub render: FluidRenderMode,
    /// Particle budget (the teapot scene's default is the report's 8000).
    pub particles: Option<usize>,
    /// Pressure solver instead of the scene's.
    pub solver: Option<SolverKind>,
    /// Where the fluid is stepped instead of the scene's choice (`--backend cpu|gpu|auto`).
    pub backend: Option<Backend>,
    /// A scene file (RON, as `assets/scenes/*.ron`) whose fluid, settings and effects replace
    /// the scene's.
    pub scene_file: Option<PathBuf>,
    /// Render `frames` frames, save the window to this PNG and exit.
    pub screenshot: Option<PathBuf>,
    /// Write every frame to this directory as `frame_00000.png`, … (a PNG sequence).
    pub record: Option<PathBuf>,
    /// Frames to render before the screenshot, or to record (then exit).
    pub frames: Option<u32>,
    /// Simulated seconds run as fast as the machine allows, once the scene is ready, before
    /// a capture's first counted frame.
    pub warmup_seconds: Option<f64>,
    /// Run the scene without a window or GPU, print one JSON line of measurements, exit.
    pub headless: bool,
    /// Simulated seconds of a headless run.
    pub seconds: Option<f64>,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            scene: SceneKind::Teapot,
            render: FluidRenderMode::Surface,
            particles: None,
            solver: None,
            backend: None,
            scene_file: None,
            screenshot: None,
            record: None,
            frames: None,
            warmup_seconds: None,
            headless: false,
            seconds: None,
        }
    }
}

/// Simulated seconds of a headless run without `--seconds`: the first 15 s of a scene.
pub const DEFAULT_HEADLESS_SECONDS: f64 = 15.0;

impl Options {
    /// True when the app renders a fixed number of frames with a fixed time per frame (for
    /// screenshots and recordings), rather than in real time.
    pub fn is_capture(&self) -> bool {
        self.screenshot.is_some() || self.record.is_some()
    }
}

/// The usage text.
pub const USAGE: &str = "\
teapot: water poured from a teapot into a cup (bevy_sph)

USAGE:
    teapot [OPTIONS]

OPTIONS:
    --scene <teapot|box>    scene to open (default teapot)
    --render <MODE>         surface | particles: how the water is drawn (default surface;
                            V switches)
    --particles <N>         particle budget (teapot default 8000)
    --solver <S>            muller2003 | wcsph | dfsph (default: the scene's)
    --backend <B>           cpu | gpu | auto: where the fluid is stepped (default auto: the
                            GPU on a hardware adapter when the scene runs there; gpu that
                            cannot run says why and continues on the CPU)
    --scene-file <PATH>     a scene file (RON) whose fluid, settings and effects replace the
                            scene's (checked first: a bad file exits with code 2)
    --screenshot <PATH>     render --frames frames (default 240), save a PNG, exit
    --record <DIR>          save every frame as DIR/frame_00000.png… (with --frames: then exit)
    --frames <N>            frames to render before the screenshot / to record
    --warmup-seconds <S>    with --screenshot or --record: first simulate S seconds in large
                            steps (30 fixed steps per frame) once the scene is ready, then
                            count the frames (e.g. the cup filled before the shot)
    --headless              no window: run the scene, print one JSON line of what it cost
                            (backend and adapter, particles, substeps, ms per substep, wall s
                            per simulated s, density error, step guards), exit
    --seconds <S>           simulated seconds of a headless run (default 15)
    -h, --help              this text

Captures advance the simulation by exactly 1/60 s per frame, whatever the frame rate.";

/// A command line that cannot be run.
#[derive(Debug, Clone, PartialEq)]
pub enum CliError {
    /// `--help` was asked for.
    Help,
    /// What is wrong, naming the option.
    Invalid(String),
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CliError::Help => f.write_str(USAGE),
            CliError::Invalid(m) => write!(f, "teapot: {m}\n(run `teapot --help` for the options)"),
        }
    }
}

impl std::error::Error for CliError {}

/// Parses the arguments after the program name.
pub fn parse(args: impl IntoIterator<Item = String>) -> Result<Options, CliError> {
    let mut o = Options::default();
    let mut args = args.into_iter();
    while let Some(flag) = args.next() {
        let mut value = |name: &str| {
            args.next()
                .ok_or_else(|| CliError::Invalid(format!("{name} needs a value")))
        };
        match flag.as_str() {
            "-h" | "--help" => return Err(CliError::Help),
            "--render" => {
                let v = value("--render")?;
                o.render = FluidRenderMode::parse(&v).ok_or_else(|| {
                    CliError::Invalid(format!(
                        "--render: unknown mode {v:?} (surface or particles)"
                    ))
                })?;
            }
            "--scene" => {
                let v = value("--scene")?;
                o.scene = SceneKind::parse(&v).ok_or_else(|| {
                    CliError::Invalid(format!("--scene: unknown scene {v:?} (teapot or box)"))
                })?;
            }
            "--particles" => {
                let v = value("--particles")?;
                let n: usize = v.parse().map_err(|_| {
                    CliError::Invalid(format!("--particles: {v:?} is not a whole number"))
                })?;
                if n == 0 || n > sph_budget_limit() {
                    return Err(CliError::Invalid(format!(
                        "--particles: {n} is out of range (1 to {})",
                        sph_budget_limit()
                    )));
                }
                o.particles = Some(n);
            }
            "--solver" => {
                let v = value("--solver")?;
                o.solver = Some(SolverKind::parse(&v).ok_or_else(|| {
                    CliError::Invalid(format!(
                        "--solver: unknown solver {v:?} (muller2003, wcsph or dfsph)"
                    ))
                })?);
            }
            "--backend" => {
                let v = value("--backend")?;
                o.backend = Some(Backend::parse(&v).ok_or_else(|| {
                    CliError::Invalid(format!(
                        "--backend: unknown backend {v:?} (cpu, gpu or auto)"
                    ))
                })?);
            }
            "--scene-file" => o.scene_file = Some(PathBuf::from(value("--scene-file")?)),
            "--screenshot" => o.screenshot = Some(PathBuf::from(value("--screenshot")?)),
            "--record" => o.record = Some(PathBuf::from(value("--record")?)),
            "--frames" => {
                let v = value("--frames")?;
                let n: u32 = v.parse().map_err(|_| {
                    CliError::Invalid(format!("--frames: {v:?} is not a whole number"))
                })?;
                if n == 0 {
                    return Err(CliError::Invalid("--frames: must be at least 1".into()));
                }
                o.frames = Some(n);
            }
            "--warmup-seconds" => {
                let v = value("--warmup-seconds")?;
                let t: f64 = v
                    .parse()
                    .ok()
                    .filter(|t: &f64| t.is_finite() && *t >= 0.0 && *t <= 3600.0)
                    .ok_or_else(|| {
                        CliError::Invalid(format!(
                            "--warmup-seconds: {v:?} is not a number of seconds in [0, 3600]"
                        ))
                    })?;
                o.warmup_seconds = Some(t);
            }
            "--headless" => o.headless = true,
            "--seconds" => {
                let v = value("--seconds")?;
                let t: f64 = v
                    .parse()
                    .ok()
                    .filter(|t: &f64| t.is_finite() && *t > 0.0 && *t <= 3600.0)
                    .ok_or_else(|| {
                        CliError::Invalid(format!(
                            "--seconds: {v:?} is not a number of seconds in (0, 3600]"
                        ))
                    })?;
                o.seconds = Some(t);
            }
            other => {
                return Err(CliError::Invalid(format!("unknown option {other:?}")));
            }
        }
    }
    if o.headless && o.is_capture() {
        return Err(CliError::Invalid(
            "--headless draws nothing: --screenshot and --record need the window".into(),
        ));
    }
    if o.warmup_seconds.is_some() && !o.is_capture() {
        return Err(CliError::Invalid(
            "--warmup-seconds comes before a capture: give --screenshot or --record".into(),
        ));
    }
    if o.seconds.is_some() && !o.headless {
        return Err(CliError::Invalid(
            "--seconds is the length of a --headless run".into(),
        ));
    }
    Ok(o)
}

fn sph_budget_limit() -> usize {
    bevy_sph::core::settings::MAX_PARTICLE_BUDGET
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(s: &str) -> Vec<String> {
        s.split_whitespace().map(String::from).collect()
    }

    #[test]
    fn defaults_open_the_teapot() {
        assert_eq!(parse(args("")).unwrap(), Options::default());
        assert!(!Options::default().is_capture());
    }

    #[test]
    fn every_option_is_read() {
        let o = parse(args(
            "--scene box --particles 2000 --solver WCSPH --screenshot a.png --frames 30",
        ))
        .unwrap();
        assert_eq!(o.scene, SceneKind::Box);
        assert_eq!(o.particles, Some(2000));
        assert_eq!(o.solver, Some(SolverKind::Wcsph));
        assert_eq!(o.screenshot, Some(PathBuf::from("a.png")));
        assert_eq!(o.frames, Some(30));
        assert!(o.is_capture());
        let o = parse(args("--record out --solver muller2003")).unwrap();
        assert_eq!(o.record, Some(PathBuf::from("out")));
        assert_eq!(o.solver, Some(SolverKind::Muller2003));
        let o = parse(args("--scene-file assets/scenes/honey.ron")).unwrap();
        assert_eq!(o.scene_file, Some(PathBuf::from("assets/scenes/honey.ron")));
        let o = parse(args("--headless --backend GPU")).unwrap();
        assert_eq!(o.backend, Some(Backend::Gpu));
        assert_eq!(Options::default().backend, None);
        let o = parse(args("--headless --seconds 2.5 --scene box")).unwrap();
        assert!(o.headless && !o.is_capture());
        assert_eq!((o.seconds, o.scene), (Some(2.5), SceneKind::Box));
        assert_eq!(
            parse(args("--render particles")).unwrap().render,
            FluidRenderMode::Particles
        );
        assert_eq!(Options::default().render, FluidRenderMode::Surface);
        let o = parse(args("--screenshot a.png --warmup-seconds 8 --frames 2")).unwrap();
        assert_eq!((o.warmup_seconds, o.frames), (Some(8.0), Some(2)));
    }

    #[test]
    fn bad_arguments_name_the_option() {
        for (line, needle) in [
            ("--scene kitchen", "--scene"),
            ("--render spheres", "--render"),
            ("--particles lots", "--particles"),
            ("--particles 0", "--particles"),
            ("--particles 999999999999", "out of range"),
            ("--solver pcisph", "--solver"),
            ("--backend cuda", "--backend"),
            ("--frames 0", "--frames"),
            ("--frames", "needs a value"),
            ("--scene-file", "needs a value"),
            ("--fast", "unknown option"),
            ("--headless --screenshot a.png", "--headless"),
            ("--seconds 3", "--headless"),
            ("--headless --seconds -1", "--seconds"),
            ("--headless --seconds NaN", "--seconds"),
            ("--warmup-seconds 5", "--screenshot"),
            ("--screenshot a.png --warmup-seconds -2", "--warmup-seconds"),
            ("--record out --warmup-seconds inf", "--warmup-seconds"),
        ] {
            match parse(args(line)) {
                Err(CliError::Invalid(m)) => assert!(m.contains(needle), "{line}: {m}"),
                other => panic!("{line}: {other:?}"),
            }
        }
        assert_eq!(parse(args("--help")), Err(CliError::Help));
    }
}
