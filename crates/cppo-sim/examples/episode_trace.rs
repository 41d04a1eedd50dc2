use cppo_sim::conformance::replay;
use cppo_sim::episode::load_episode;
use std::path::Path;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let path = Path::new(&args[1]);
    let id: u32 = args[2].parse().unwrap();
    let file = load_episode(path).unwrap();
    let r = replay(&file, path).unwrap();
    for (gs, ws) in r.steps.iter().zip(&file.steps) {
        for (gf, wf) in gs.frames.iter().zip(&ws.frames) {
            let g = gf.vehicles.iter().find(|v| v.id == id);
            let w = wf.vehicles.iter().find(|v| v.id == id);
            if let (Some(g), Some(w)) = (g, w) {
                println!("{} reg={} dx={:.2e} dy={:.2e} dh={:.2e} dv={:.2e} dsteer={:.2e} dacc={:.2e} v={:.4}", wf.frame, wf.regulation,
                    g.position.x - w.x, g.position.y - w.y, g.heading - w.h, g.speed - w.v, g.steering - w.steer, g.acceleration - w.acc, w.v);
            }
        }
    }
}
