// scratch: uniform average of checkpoints' weights (experiment, not committed)
use flyonic::trainer::checkpoint::{save, Checkpoint};
use flyonic::trainer::learner::Learner;
use std::path::PathBuf;
fn main() -> flyonic::Result<()> {
    let args: Vec<PathBuf> = std::env::args().skip(1).map(PathBuf::from).collect();
    let (out, ins) = args.split_last().unwrap();
    let last = Checkpoint::read(ins.last().unwrap())?;
    let mut l = Learner::new(&last.config, last.meta.obs_dim, last.meta.action_dim)?;
    let obs = last.restore(&mut l)?;
    let mut acc = vec![0f64; l.net.params.len()];
    let mut tmp = l.net.clone();
    for p in ins {
        Checkpoint::read(p)?.load_weights(&mut tmp)?;
        for (a, v) in acc.iter_mut().zip(&tmp.params) {
            *a += *v as f64;
        }
    }
    for (p, a) in l.net.params.iter_mut().zip(&acc) {
        *p = (*a / ins.len() as f64) as f32;
    }
    save(
        out,
        &l,
        &last.meta.env_kind,
        &obs,
        last.meta.env_state.clone(),
        last.meta.run.clone(),
    )
}
