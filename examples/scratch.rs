use hiirl::irl::irlff::*;
use hiirl::irl::net::NetKind;
use hiirl::irl::rollout::rollout_greedy;
use hiirl::irl::*;
use hiirl::world::grid::GridLayout;
use hiirl::world::*;
use std::time::Instant;
fn grid(path: &str) -> World {
    let txt = std::fs::read_to_string(path).unwrap();
    let rows: Vec<&[u8]> = txt.lines().map(|l| l.as_bytes()).collect();
    let (h, w) = (rows.len(), rows[0].len());
    let mut id = vec![None; h * w];
    let mut cells = vec![];
    let mut n = 0;
    let (mut start, mut goal) = (0, 0);
    for r in 0..h { for c in 0..w { if rows[r][c] != b'1' { id[r*w+c] = Some(n); cells.push((r as u32,c as u32)); if rows[r][c]==b'4' {start=n} if rows[r][c]==b'3' {goal=n} n+=1; } } }
    let mut next = vec![];
    for r in 0..h { for c in 0..w { let Some(me) = id[r*w+c] else {continue};
        for (dr, dc) in [(0i32,0i32),(-1,0),(1,0),(0,-1),(0,1)] {
            let (rr, cc) = (r as i32+dr, c as i32+dc);
            let t = if rr<0||cc<0||rr>=h as i32||cc>=w as i32 { me } else { id[rr as usize*w+cc as usize].unwrap_or(me) };
            next.push(t);
        }}}
    let walls = rows.iter().flat_map(|r| r.iter().map(|&b| b == b'1')).collect();
    World { name: path.into(), description: String::new(), mdp: Mdp::new(next, start, vec![goal]),
      layout: Layout::Grid(GridLayout { rows: h, cols: w, walls, cells, state_at: id }), subgoals: vec![], test_starts: vec![], train_starts: vec![start] }
}
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let world = grid(&args[1]);
    let net = NetKind::parse(&args[2]).unwrap();
    let lr: f64 = args[3].parse().unwrap();
    let iters: usize = args[4].parse().unwrap();
    let gamma: f64 = args[5].parse().unwrap();
    let mdp = &world.mdp;
    let demo = paths::shortest_path(mdp, mdp.start, &mdp.goals).unwrap();
    println!("states {} optimal {}", mdp.n_states, demo.len());
    let cfg = TrainConfig { net, lr, iters, planner: PlannerConfig { gamma, ..Default::default() }, ..Default::default() };
    let t0 = Instant::now();
    let mut tr = Trainer::new(&world, cfg, 1).unwrap();
    println!("build {:?}", t0.elapsed());
    for round in 0..3 {
        let t = Instant::now();
        let n = tr.train_round(&world, &[demo.clone()], &[], None, |r| if r.iter % 20 == 0 { println!("  it {} nll {:.3} sweeps {}", r.iter, r.nll, r.sweeps) }).unwrap();
        let el = t.elapsed();
        let plan = tr.plan(&world);
        let ro = rollout_greedy(mdp, &plan, mdp.start, 200);
        println!("round {round}: {n} iters, {:?}/iter, greedy {} steps reached {}", el / n as u32, ro.len(), mdp.is_goal(ro.last()));
    }
}
