use cemdem::io::scene::Scene;
use cemdem::lab;
use cemdem::solver::DamagePlastic;
fn main() {
    let scene = Scene::load(std::path::Path::new("data/scenes/quick_monotonic.toml")).unwrap();
    let law = DamagePlastic { params: scene.cohesive_params() };
    let mut p = lab::prepare(&scene, law).unwrap();
    let s = &mut p.solver;
    for r in &s.rollers { println!("roller x {:.4} y {:.6}", r.x, r.y); }
    for k in 0..40000u64 {
        s.rollers[2].vy = -1e-3; s.rollers[3].vy = -1e-3;
        s.step();
        if k % 2000 == 0 {
            let n = s.particles.len() as f64;
            let my: f64 = (0..s.particles.len()).map(|i| s.particles.y[i]-s.particles.y0[i]).sum::<f64>()/n;
            println!("step {k} R: {:.3} {:.3} {:.3} {:.3}  roller y {:.7} mean dy {:.3e} defl {:.3e} contacts {}",
              s.rollers[0].reaction_y, s.rollers[1].reaction_y, s.rollers[2].reaction_y, s.rollers[3].reaction_y,
              s.rollers[2].y, my, p.gauges.deflection(&s.particles), s.contacts.pairs.len());
        }
    }
}
