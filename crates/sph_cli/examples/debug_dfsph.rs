use sph::prelude::*;
use sph_cli::dambreak::*;
fn main() {
    let spec = DamBreakSpec::from_json(BUNDLED_SPEC).unwrap();
    for (div, warm) in [(true, true), (true, false)] {
        let mut w = spec.build("DFSPH").unwrap();
        let mut s = *w.settings();
        if let SolverSettings::Dfsph {
            divergence_solve,
            warm_start,
            ..
        } = &mut s.solver
        {
            *divergence_solve = div;
            *warm_start = warm;
        }
        w.set_settings(s).unwrap();
        let mut line = format!("div {div} warm {warm}:");
        for step in 0..200 {
            let st = w.step(0.001);
            if step % 20 == 19 {
                line += &format!(
                    " {:.1}/{:.1}%/{}",
                    st.max_speed,
                    st.density_error_max * 100.0,
                    st.pressure_iterations
                );
            }
        }
        println!("{line}");
    }
}
