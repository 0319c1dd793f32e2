use cemdem::io::scene::Scene;
use cemdem::lab;
use cemdem::solver::DamagePlastic;
fn main() {
    let scene = Scene::load(std::path::Path::new("data/scenes/quick_monotonic.toml")).unwrap();
    let law = DamagePlastic { params: scene.cohesive_params() };
    let mut p = lab::prepare(&scene, law).unwrap();
    let s = &mut p.solver;
    for k in 0..20001u64 {
        s.rollers[2].vy = -1e-3; s.rollers[3].vy = -1e-3;
        s.step();
        if k % 2000 == 0 {
            let pp = &s.particles;
            let mut sums = [0.0f64; 8]; let mut cnt = [0usize; 8];
            for i in 0..pp.len() { let b = ((pp.x0[i] / 0.025) as usize).min(7); sums[b] += pp.y[i]-pp.y0[i]; cnt[b]+=1; }
            let v: Vec<String> = (0..8).map(|b| format!("{:+.2e}", sums[b]/cnt[b] as f64)).collect();
            let ke = pp.kinetic_energy();
            println!("step {k}: {} KE {:.2e} SE {:.2e} Fsum ", v.join(" "), ke, s.strain_energy());
        }
    }
}
