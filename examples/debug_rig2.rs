use cemdem::io::scene::Scene;
use cemdem::lab;
use cemdem::solver::DamagePlastic;
fn main() {
    let scene = Scene::load(std::path::Path::new("data/scenes/quick_monotonic.toml")).unwrap();
    let law = DamagePlastic { params: scene.cohesive_params() };
    let mut p = lab::prepare(&scene, law).unwrap();
    let s = &mut p.solver;
    for (ri, r) in s.rollers.iter().enumerate() {
        let pp = &s.particles;
        let mut best = (f64::INFINITY, 0);
        for k in 0..pp.len() {
            let g = ((pp.x[k]-r.x).powi(2)+(pp.y[k]-r.y).powi(2)).sqrt() - r.radius - pp.radius[k];
            if g < best.0 { best = (g, k); }
        }
        let k = best.1;
        let nb = s.bonds.iter().filter(|b| b.i as usize == k || b.j as usize == k).count();
        println!("roller {ri} closest disc {k} gap {:.3e} r {:.4e} at ({:.5},{:.5}) bonds {nb}", best.0, pp.radius[k], pp.x[k], pp.y[k]);
    }
    for k in 0..20000u64 {
        s.rollers[2].vy = -1e-3; s.rollers[3].vy = -1e-3;
        s.step();
        if k % 4000 == 0 {
            let pp = &s.particles;
            let r = &s.rollers[0];
            let mut best = (f64::INFINITY, 0);
            for k in 0..pp.len() {
                let g = ((pp.x[k]-r.x).powi(2)+(pp.y[k]-r.y).powi(2)).sqrt() - r.radius - pp.radius[k];
                if g < best.0 { best = (g, k); }
            }
            println!("step {k}: support0 closest {} gap {:.3e}", best.1, best.0);
        }
    }
}
