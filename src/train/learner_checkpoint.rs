//! A learner to and from a checkpoint (the file's layout and reader are [`crate::checkpoint`]):
//! [`save`] and [`encode`] write everything a resumed run needs, [`Checkpoint::restore`] puts it
//! back into a learner built from the same config.

use crate::checkpoint::format::*;
use crate::checkpoint::Checkpoint;
use crate::io::write_atomic;
use crate::train::learner::Learner;
use crate::Result;
use safetensors::Dtype;
use std::path::Path;

/// Save the learner, the current observations, the envs' state and the run's bookkeeping
/// ([`encode`], then written atomically).
pub fn save(
    path: &Path,
    learner: &Learner,
    env_kind: &str,
    obs: &[f64],
    env_state: Option<serde_json::Value>,
    run: serde_json::Value,
) -> Result<()> {
    write_atomic(path, &encode(learner, env_kind, obs, env_state, run)?)
}

/// The bytes of a checkpoint file of the learner, the current observations, the envs' state and
/// the run's bookkeeping (module docs).
pub fn encode(
    learner: &Learner,
    env_kind: &str,
    obs: &[f64],
    env_state: Option<serde_json::Value>,
    run: serde_json::Value,
) -> Result<Vec<u8>> {
    let net = &learner.net;
    let mut named: Vec<NamedTensor> = Vec::new();
    for t in net.tensors() {
        let r = t.offset..t.offset + t.len();
        named.push((
            t.name.clone(),
            Dtype::F32,
            t.shape.clone(),
            f32_bytes(&net.params[r.clone()]),
        ));
        named.push((
            format!("optimizer.exp_avg.{}", t.name),
            Dtype::F32,
            t.shape.clone(),
            f32_bytes(&learner.adam.m[r.clone()]),
        ));
        named.push((
            format!("optimizer.exp_avg_sq.{}", t.name),
            Dtype::F32,
            t.shape.clone(),
            f32_bytes(&learner.adam.v[r]),
        ));
    }
    for (stem, stats) in [
        ("obs_norm", &learner.obs_norm),
        ("critic_norm", &learner.critic_norm),
    ] {
        if let Some(s) = stats {
            named.push((
                format!("{stem}.mean"),
                Dtype::F64,
                vec![s.dim()],
                f64_bytes(&s.mean),
            ));
            named.push((
                format!("{stem}.var"),
                Dtype::F64,
                vec![s.dim()],
                f64_bytes(&s.var),
            ));
        }
    }
    let b = &learner.buffer;
    let (n, od, na) = (b.num_envs, b.obs_dim, b.action_dim);
    let rows = b.len * n;
    if rows > 0 {
        named.push((
            "rollout.obs".into(),
            Dtype::F32,
            vec![rows, od],
            f32_bytes(&b.obs[..rows * od]),
        ));
        if b.critic_dim > 0 {
            let cd = b.critic_dim;
            named.push((
                "rollout.critic_obs".into(),
                Dtype::F32,
                vec![rows, cd],
                f32_bytes(&b.critic_obs[..rows * cd]),
            ));
        }
        named.push((
            "rollout.actions".into(),
            Dtype::F32,
            vec![rows, na],
            f32_bytes(&b.actions[..rows * na]),
        ));
        named.push((
            "rollout.log_probs".into(),
            Dtype::F32,
            vec![rows],
            f32_bytes(&b.log_probs[..rows]),
        ));
        named.push((
            "rollout.rewards".into(),
            Dtype::F64,
            vec![rows],
            f64_bytes(&b.rewards[..rows]),
        ));
        named.push((
            "rollout.dones".into(),
            Dtype::U8,
            vec![rows],
            b.dones[..rows].iter().map(|&d| d as u8).collect(),
        ));
    }
    named.push(("env.obs".into(), Dtype::F64, vec![n, od], f64_bytes(obs)));

    let a = &learner.adam;
    let meta = CheckpointMeta {
        format: FORMAT.into(),
        version: VERSION,
        flyonic_version: env!("CARGO_PKG_VERSION").into(),
        env_kind: env_kind.into(),
        obs_dim: od,
        action_dim: na,
        config_toml: learner.cfg.to_toml_string()?,
        step: learner.step,
        updates: learner.updates,
        adam: AdamMeta {
            lr: a.lr,
            beta1: a.beta1,
            beta2: a.beta2,
            eps: a.eps,
            beta_pow: a.beta_pow,
            steps: a.steps,
        },
        policy_rng: learner.policy_rng.clone(),
        shuffle_rng: learner.shuffle_rng.clone(),
        obs_norm_count: learner.obs_norm.as_ref().map(|s| s.count),
        critic_norm_count: learner.critic_norm.as_ref().map(|s| s.count),
        rollout_len: b.len,
        env_state,
        run,
        checksum: Some(CHECKSUM_ALGORITHM.into()),
        policy_only: false,
    };
    serialize(&named, &meta)
}

impl Checkpoint {
    /// Restore everything a resumed run needs into `learner` (built from the same config).
    /// Returns the saved current observations.
    pub fn restore(&self, learner: &mut Learner) -> Result<Vec<f64>> {
        self.require_training_state(
            "resuming a run",
            "resume from the run's own checkpoint.safetensors (or one in its checkpoints/)",
        )?;
        self.load_weights(&mut learner.net)?;
        self.load_adam(&learner.net, &mut learner.adam)?;
        learner.adam.lr = self.meta.adam.lr;
        learner.obs_norm = self.obs_norm()?;
        learner.critic_norm = self.critic_norm()?;
        learner.policy_rng = self.meta.policy_rng.clone();
        learner.shuffle_rng = self.meta.shuffle_rng.clone();
        learner.step = self.meta.step;
        learner.updates = self.meta.updates;
        let b = &mut learner.buffer;
        let (n, od, na) = (b.num_envs, b.obs_dim, b.action_dim);
        let len = self.meta.rollout_len;
        if len > b.steps + 1 {
            return Err(self.err(format!(
                "rollout length {len} exceeds the buffer ({} slots)",
                b.steps + 1
            )));
        }
        let rows = len * n;
        if rows > 0 {
            b.obs[..rows * od].copy_from_slice(&self.read_f32("rollout.obs", &[rows, od])?);
            let cd = b.critic_dim;
            if cd > 0 {
                b.critic_obs[..rows * cd].copy_from_slice(&self.read_f32("rollout.critic_obs", &[rows, cd])?);
            }
            b.actions[..rows * na].copy_from_slice(&self.read_f32("rollout.actions", &[rows, na])?);
            b.log_probs[..rows].copy_from_slice(&self.read_f32("rollout.log_probs", &[rows])?);
            b.rewards[..rows].copy_from_slice(&self.read_f64("rollout.rewards", rows)?);
            let st = self.tensors();
            let d = st
                .tensor("rollout.dones")
                .map_err(|_| self.err("tensor `rollout.dones` is missing".into()))?;
            if d.data().len() != rows {
                return Err(self.err("tensor `rollout.dones` has the wrong length".into()));
            }
            b.dones[..rows]
                .iter_mut()
                .zip(d.data())
                .for_each(|(x, &v)| *x = v != 0);
        }
        b.len = len;
        self.read_f64("env.obs", n * od)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::checkpoint::reader::*;
    use crate::config::TrainConfig;
    use crate::policy::{ActorCritic, RunningMeanStd};
    use safetensors::SafeTensors;
    use std::path::PathBuf;

    fn toy() -> TrainConfig {
        TrainConfig::from_toml_str(
            include_str!(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/configs/recipes/point_mass.toml"
            )),
            Path::new("point_mass.toml"),
        )
        .unwrap()
    }

    fn tmp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("flyonic-ckpt-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d.join("c.safetensors")
    }

    /// A small office learner (`critic_course` segments for its critic), its ADAM moments made
    /// non-zero, saved at `tmp(name)`.
    fn office_saved(name: &str, critic_course: usize) -> (Learner, PathBuf) {
        office_saved_with(name, critic_course, &[6, 5])
    }

    /// [`office_saved`] with the hidden widths `hidden`.
    fn office_saved_with(name: &str, critic_course: usize, hidden: &[usize]) -> (Learner, PathBuf) {
        let text = format!(
            "[env]\nenv = \"office\"\n[policy]\nhidden = {hidden:?}\nobs_norm = true\ncritic_course = {critic_course}\n\
             [ppo]\nnum_envs = 2\nrollout_steps = 8\n"
        );
        let cfg = TrainConfig::from_toml_str(&text, Path::new("t.toml")).unwrap();
        let mut l = Learner::new(&cfg, 21, 4).unwrap();
        let n = l.net.params.len();
        l.adam.m = (0..n).map(|i| 1.0 + i as f32).collect();
        l.adam.v = (0..n).map(|i| 2.0 + i as f32).collect();
        let p = tmp(name);
        save(&p, &l, "office", &[0.0; 42], None, serde_json::Value::Null).unwrap();
        (l, p)
    }

    /// A critic that saw only the observation, loaded into one that also sees the course: the
    /// actor is the same, the critic gives the same value whatever the course inputs hold, and
    /// the new columns and their ADAM moments are zero. Changing or dropping a course is refused.
    #[test]
    fn a_warm_start_adds_zero_course_columns_to_the_critic() {
        use crate::policy::MlpWorkspace;
        let (plain, p) = office_saved("critic-widen", 0);
        let (mut wide, _) = office_saved("critic-wide", 2);
        let ck = Checkpoint::read(&p).unwrap();
        ck.load_weights(&mut wide.net).unwrap();
        ck.load_adam(&wide.net, &mut wide.adam).unwrap();
        let (a, b) = (plain.net.actor(), wide.net.actor());
        assert_eq!(
            &plain.net.params[a.layers()[0].weight..a.end()],
            &wide.net.params[b.layers()[0].weight..b.end()]
        );
        let first = &wide.net.critic().layers()[0];
        assert_eq!((first.in_dim, first.out_dim), (21 + 7, 6));
        for row in 0..6 {
            for c in 21..28 {
                let i = first.weight + row * 28 + c;
                assert_eq!(
                    (wide.net.params[i], wide.adam.m[i], wide.adam.v[i]),
                    (0.0, 0.0, 0.0)
                );
            }
        }
        let obs: Vec<f32> = (0..21).map(|i| (i as f32 * 0.37).sin()).collect();
        let mut with_course = obs.clone();
        with_course.extend((0..7).map(|i| 3.0 - i as f32));
        let mut w1 = MlpWorkspace::new(plain.net.critic(), 1);
        let mut w2 = MlpWorkspace::new(wide.net.critic(), 1);
        plain.net.critic().forward(&plain.net.params, &obs, 1, &mut w1);
        wide.net
            .critic()
            .forward(&wide.net.params, &with_course, 1, &mut w2);
        assert_eq!(w1.output(1), w2.output(1));

        let (_, p2) = office_saved("critic-two", 2);
        let ck2 = Checkpoint::read(&p2).unwrap();
        for m in [0, 3] {
            let (mut other, _) = office_saved(&format!("critic-to-{m}"), m);
            let e = ck2.load_weights(&mut other.net).unwrap_err().to_string();
            assert!(e.contains("policy.critic_course") && e.contains("= 2"), "{e}");
        }
    }

    /// Hidden widths [6, 5] loaded into [9, 7], with a course added to the critic too: every
    /// stored entry is copied, the new columns of stored rows and every new ADAM moment are 0, the
    /// new rows keep the network's fresh values, and both networks compute what the stored ones
    /// did. Fewer layers, or a narrower one, are refused naming `policy.hidden`.
    #[test]
    fn a_warm_start_widens_hidden_layers_and_keeps_the_function() {
        use crate::policy::MlpWorkspace;
        let (small, p) = office_saved("hidden-small", 0);
        let (mut wide, _) = office_saved_with("hidden-wide", 2, &[9, 7]);
        let fresh = wide.net.params.clone();
        let ck = Checkpoint::read(&p).unwrap();
        ck.load_weights(&mut wide.net).unwrap();
        ck.load_adam(&wide.net, &mut wide.adam).unwrap();
        for t in wide.net.tensors() {
            let s = small.net.tensors().iter().find(|s| s.name == t.name).unwrap();
            let (r, c) = (t.shape[0], t.shape.get(1).copied().unwrap_or(1));
            let (r0, c0) = (s.shape[0], s.shape.get(1).copied().unwrap_or(1));
            for i in 0..r {
                for j in 0..c {
                    let k = t.offset + i * c + j;
                    let stored = (i < r0 && j < c0).then(|| s.offset + i * c0 + j);
                    let want = match stored {
                        Some(k0) => (small.net.params[k0], small.adam.m[k0], small.adam.v[k0]),
                        None if i < r0 => (0.0, 0.0, 0.0),
                        None => (fresh[k], 0.0, 0.0),
                    };
                    let got = (wide.net.params[k], wide.adam.m[k], wide.adam.v[k]);
                    assert_eq!(got, want, "{} [{i}, {j}]", t.name);
                }
            }
        }
        // A new row of a hidden layer keeps its fresh (non-zero) weights.
        let l1 = &wide.net.actor().layers()[1];
        assert!(fresh[l1.weight + 6 * 9..l1.weight + 7 * 9]
            .iter()
            .any(|&x| x != 0.0));
        let obs: Vec<f32> = (0..21).map(|i| (i as f32 * 0.37).sin()).collect();
        let mut with_course = obs.clone();
        with_course.extend((0..7).map(|i| 3.0 - i as f32));
        for (a, b, xa, xb, n) in [
            (small.net.actor(), wide.net.actor(), &obs, &obs, 4),
            (small.net.critic(), wide.net.critic(), &obs, &with_course, 1),
        ] {
            let (mut wa, mut wb) = (MlpWorkspace::new(a, 1), MlpWorkspace::new(b, 1));
            a.forward(&small.net.params, xa, 1, &mut wa);
            b.forward(&wide.net.params, xb, 1, &mut wb);
            for (u, v) in wa.output(1)[..n].iter().zip(&wb.output(1)[..n]) {
                approx::assert_relative_eq!(*u, *v, max_relative = 1e-5);
            }
        }
        for hidden in [&[9][..], &[4, 7], &[9, 7, 5]] {
            let (mut other, _) = office_saved_with(&format!("hidden-to-{}", hidden.len()), 0, hidden);
            let e = ck.load_weights(&mut other.net).unwrap_err().to_string();
            assert!(e.contains("policy.hidden") && e.contains("[6, 5]"), "{e}");
        }
    }

    /// The toy config, a fresh learner for it, and its checkpoint saved at `tmp(name)`.
    fn saved(name: &str) -> (TrainConfig, Learner, PathBuf) {
        let cfg = toy();
        let l = Learner::new(&cfg, 2, 1).unwrap();
        let p = tmp(name);
        save(&p, &l, "point_mass", &[0.0; 16], None, serde_json::Value::Null).unwrap();
        (cfg, l, p)
    }

    #[test]
    fn weights_round_trip_and_pytorch_layout() {
        let (_, l, p) = saved("rt");
        let c = Checkpoint::read(&p).unwrap();
        assert_eq!(
            (c.meta.env_kind.as_str(), c.meta.obs_dim, c.meta.step),
            ("point_mass", 2, 0)
        );
        let pol = c.policy().unwrap();
        assert_eq!(pol.net.params, l.net.params);
        // `actor.trunk.0.weight` is [32, 2] row-major: element (o, i) at o·2 + i, as torch.nn.Linear.
        let bytes = std::fs::read(&p).unwrap();
        let st = SafeTensors::deserialize(&bytes).unwrap();
        let w = st.tensor("actor.trunk.0.weight").unwrap();
        assert_eq!(w.shape(), &[32, 2]);
        let l0 = &l.net.actor().layers()[0];
        let w01 = f32::from_le_bytes(w.data()[4..8].try_into().unwrap());
        assert_eq!(w01, l.net.params[l0.weight + 1]);
        assert!(st.names().contains(&"optimizer.exp_avg.critic.out.bias"));
    }

    #[test]
    fn corrupt_and_mismatched_files_are_refused_clearly() {
        let (cfg, _, p) = saved("bad");
        let mut bytes = std::fs::read(&p).unwrap();
        // Truncated file.
        std::fs::write(&p, &bytes[..bytes.len() / 2]).unwrap();
        let e = Checkpoint::read(&p).err().unwrap().to_string();
        assert!(e.contains("corrupt or truncated"), "{e}");
        // Not a safetensors file at all.
        std::fs::write(&p, b"hello world, definitely not a checkpoint").unwrap();
        assert!(Checkpoint::read(&p)
            .err()
            .unwrap()
            .to_string()
            .contains("not a valid safetensors"));
        // Other sizes: a network with other hidden widths refuses the weights, naming the tensor.
        bytes.truncate(bytes.len());
        std::fs::write(&p, &bytes).unwrap();
        let c = Checkpoint::read(&p).unwrap();
        let mut other = cfg.clone();
        other.policy.hidden = vec![16, 16];
        let mut net = ActorCritic::<f32>::zeros(&other.network_spec(2, 1)).unwrap();
        let e = c.load_weights(&mut net).unwrap_err().to_string();
        assert!(
            e.contains("policy.hidden") && e.contains("[16, 16]") && e.contains("[32, 32]"),
            "{e}"
        );
        // Other env sizes, straight into `load_weights`: the message names the checkpoint's env
        // once and both sizes (it used to name the checkpoint's env as "this env" too).
        let mut wide = ActorCritic::<f32>::zeros(&cfg.network_spec(21, 4)).unwrap();
        let e = c.load_weights(&mut wide).unwrap_err().to_string();
        assert_eq!(e.matches("point_mass").count(), 1, "{e}");
        assert!(
            e.contains("observations 2, actions 1") && e.contains("observations 21, actions 4"),
            "{e}"
        );
        let e = c.check_dims("quadrotor3d", 21, 4).unwrap_err().to_string();
        assert!(
            e.contains("point_mass") && e.contains("quadrotor3d") && e.contains("21"),
            "{e}"
        );
    }

    #[test]
    fn warm_start_refuses_other_activation_log_std_squash_or_obs_norm() {
        use crate::config::SquashKind;
        use crate::policy::{Activation, LogStdMode};
        let (cfg, _, p) = saved("compat");
        let c = Checkpoint::read(&p).unwrap();
        c.check_policy_compat(&cfg.policy).unwrap();
        // The toy config keeps the faithful kinds: tanh, state-dependent logσ, raw actions, no
        // observation statistics; change one at a time, expecting "invalid FIELD = NEW: … FIELD = OLD".
        let was = &cfg.policy;
        assert_eq!(
            (was.activation, was.log_std, was.squash, was.obs_norm),
            (
                Activation::Tanh,
                LogStdMode::StateDependent,
                SquashKind::None,
                false
            )
        );
        let mut cases = Vec::new();
        let mut p = was.clone();
        p.activation = Activation::Relu;
        cases.push(("policy.activation", p, "tanh", "relu"));
        let mut p = was.clone();
        p.log_std = LogStdMode::StateIndependent;
        cases.push(("policy.log_std", p, "state_dependent", "state_independent"));
        let mut p = was.clone();
        p.squash = SquashKind::Clip;
        cases.push(("policy.squash", p, "none", "clip"));
        let mut p = was.clone();
        p.obs_norm = true;
        cases.push(("policy.obs_norm", p, "false", "true"));
        for (field, other, old, new) in cases {
            let e = c.check_policy_compat(&other).unwrap_err().to_string();
            assert!(
                e.contains(&format!("invalid {field} = {new}")) && e.contains(&format!("{field} = {old}")),
                "{e}"
            );
        }
        // Same kinds with other sizes pass this check (the tensors are compared on load).
        let mut other = cfg.policy.clone();
        other.hidden = vec![7];
        c.check_policy_compat(&other).unwrap();
    }

    /// Where a tensor's bytes lie in the file.
    fn data_offset(bytes: &[u8], name: &str) -> usize {
        let st = SafeTensors::deserialize(bytes).unwrap();
        st.tensor(name).unwrap().data().as_ptr() as usize - bytes.as_ptr() as usize
    }

    #[test]
    fn a_changed_byte_in_a_tensor_or_the_metadata_is_refused_and_old_files_load() {
        let (_, l, p) = saved("sum");
        let good = std::fs::read(&p).unwrap();
        Checkpoint::read(&p).unwrap();
        let refused = |bytes: &[u8]| {
            Checkpoint::from_bytes(&p, bytes.to_vec())
                .err()
                .map(|e| e.to_string())
        };
        // One bit of a weight (a valid file otherwise: this used to change evaluation results).
        let mut b = good.clone();
        b[data_offset(&good, "actor.trunk.0.weight") + 5] ^= 0x10;
        let e = refused(&b).expect("a flipped weight bit must be refused");
        assert!(e.contains("checksum mismatch") && e.contains("corrupt"), "{e}");
        // The same length of metadata text, changed: the learning rate inside the embedded config.
        let text = String::from_utf8_lossy(&good).into_owned();
        let at = text
            .find("lr = 0.003")
            .expect("the embedded config holds the toy lr");
        let mut b = good.clone();
        b[at + "lr = 0.00".len()] = b'4';
        let e = refused(&b).expect("a changed config must be refused");
        assert!(e.contains("checksum mismatch"), "{e}");
        // A changed plain metadata entry ("env").
        let at = text.find("\"env\":\"point_mass\"").expect("env entry");
        let mut b = good.clone();
        b[at + 8] = b'P';
        assert!(refused(&b).unwrap().contains("checksum mismatch"));
        // Every single-bit flip is refused (as a checksum mismatch or as an invalid file): each
        // FNV-1a step is a bijection of the state for a given byte. Every third byte of the
        // header (sizes, names, shapes, metadata) and every 61st of the tensor data (all bytes
        // take ~20 s).
        let header_end = 8 + u64::from_le_bytes(good[..8].try_into().unwrap()) as usize;
        for i in (0..header_end)
            .step_by(3)
            .chain((header_end..good.len()).step_by(61))
        {
            let mut b = good.clone();
            b[i] ^= 1 << (i % 8);
            assert!(
                refused(&b).is_some(),
                "flip of bit {} in byte {i} accepted",
                i % 8
            );
        }
        // A file without the checksum (all checkpoints written before it existed) loads; the
        // entry removed from a file that says it has one is refused.
        let (_, md) = SafeTensors::read_metadata(&good).unwrap();
        let mut md = md.metadata().clone().unwrap();
        md.remove(CHECKSUM_KEY);
        let st = SafeTensors::deserialize(&good).unwrap();
        let cut = safetensors::serialize(st.tensors(), Some(md.clone())).unwrap();
        assert!(refused(&cut)
            .unwrap()
            .contains("`checksum` metadata entry is missing"));
        let mut meta: serde_json::Value = serde_json::from_str(&md["flyonic"]).unwrap();
        meta.as_object_mut().unwrap().remove("checksum");
        md.insert("flyonic".into(), meta.to_string());
        let st = SafeTensors::deserialize(&good).unwrap();
        let old = safetensors::serialize(st.tensors(), Some(md)).unwrap();
        std::fs::write(&p, &old).unwrap();
        let c = Checkpoint::read(&p).unwrap();
        assert_eq!(c.policy().unwrap().net.params, l.net.params);
    }

    /// Non-finite or out-of-range optimiser and rollout state is refused on load, naming the file
    /// and the tensor (it used to surface later as "training diverged").
    #[test]
    fn corrupt_optimizer_and_rollout_state_is_refused_naming_the_tensor() {
        let cfg = toy();
        let base = Learner::new(&cfg, 2, 1).unwrap();
        let p = tmp("state");
        type Spoil = fn(&mut Learner, &mut Vec<f64>);
        let cases: [(Spoil, &str); 9] = [
            (
                |l, _| l.adam.m[3] = f32::NAN,
                "`optimizer.exp_avg.actor.trunk.0.weight` holds a non-finite value (NaN) at index 3",
            ),
            (
                |l, _| l.adam.v[0] = f32::INFINITY,
                "`optimizer.exp_avg_sq.actor.trunk.0.weight` holds a non-finite value (inf)",
            ),
            (
                |l, _| l.adam.v[0] = -1.0,
                "`optimizer.exp_avg_sq.actor.trunk.0.weight` holds a negative second moment",
            ),
            (
                |l, _| l.adam.beta_pow = [1.5, 0.5],
                "`adam.beta_pow` = [1.5, 0.5] is out of range",
            ),
            // β-powers of 1 make the bias correction 1/(1 − βp) infinite: the first update of the
            // resumed run would be non-finite.
            (
                |l, _| l.adam.beta_pow = [1.0, 1.0],
                "`adam.beta_pow` = [1.0, 1.0] is out of range",
            ),
            (|l, _| l.adam.eps = 0.0, "`adam.eps` = 0 is out of range"),
            (
                |l, _| {
                    l.buffer.len = 1;
                    l.buffer.rewards[5] = f64::NEG_INFINITY;
                },
                "`rollout.rewards` holds a non-finite value (-inf) at index 5",
            ),
            (
                |l, _| {
                    l.buffer.len = 1;
                    l.buffer.obs[1] = f32::NAN;
                },
                "`rollout.obs` holds a non-finite value (NaN) at index 1",
            ),
            (
                |_, obs| obs[15] = f64::NAN,
                "`env.obs` holds a non-finite value (NaN) at index 15",
            ),
        ];
        for (spoil, expect) in cases {
            let mut l = Learner::new(&cfg, 2, 1).unwrap();
            let mut obs = vec![0.0; 16];
            spoil(&mut l, &mut obs);
            save(&p, &l, "point_mass", &obs, None, serde_json::Value::Null).unwrap();
            let c = Checkpoint::read(&p).unwrap();
            let mut fresh = Learner::new(&cfg, 2, 1).unwrap();
            let e = c.restore(&mut fresh).unwrap_err().to_string();
            assert!(
                e.contains(expect) && e.contains(&p.display().to_string()),
                "{e}\nexpected: {expect}"
            );
        }
        // The clean state restores.
        save(&p, &base, "point_mass", &[0.0; 16], None, serde_json::Value::Null).unwrap();
        let mut fresh = Learner::new(&cfg, 2, 1).unwrap();
        Checkpoint::read(&p).unwrap().restore(&mut fresh).unwrap();
    }

    /// Counters edited into a checkpoint (its checksum recomputed, as `save` does) are refused when
    /// it is read, naming the counter: a step whose transitions overflow the exact integers of the
    /// CSV files, more updates than steps, a negative count.
    #[test]
    fn forged_counters_are_refused_on_read() {
        let cfg = toy();
        let p = tmp("forged");
        type Forge = fn(&mut Learner);
        let cases: [(Forge, &str); 3] = [
            (
                |l| l.step = 1 << 63,
                "step 9223372036854775808 × 8 envs exceeds 2^53 transitions",
            ),
            (
                |l| {
                    l.step = 10;
                    l.updates = 11;
                },
                "11 updates in 10 vector steps",
            ),
            (
                |l| {
                    l.obs_norm = Some(RunningMeanStd::new(2));
                    l.obs_norm.as_mut().unwrap().count = -1.0;
                },
                "obs_norm_count = -1 must be finite and ≥ 0",
            ),
        ];
        for (forge, expect) in cases {
            let mut l = Learner::new(&cfg, 2, 1).unwrap();
            forge(&mut l);
            save(&p, &l, "point_mass", &[0.0; 16], None, serde_json::Value::Null).unwrap();
            let e = Checkpoint::read(&p)
                .err()
                .map(|e| e.to_string())
                .unwrap_or_default();
            assert!(
                e.contains(expect) && e.contains(&p.display().to_string()),
                "{e}\nexpected: {expect}"
            );
        }
    }

    /// A checkpoint whose embedded config declares a huge network is refused before the network
    /// is built (`eval` and `fly` used to abort out of memory).
    #[test]
    fn declared_network_sizes_are_checked_against_the_file_before_building() {
        let p = tmp("huge");
        let write = |hidden: &[usize]| {
            let mut l = Learner::new(&toy(), 2, 1).unwrap();
            l.cfg.policy.hidden = hidden.to_vec();
            save(&p, &l, "point_mass", &[0.0; 16], None, serde_json::Value::Null).unwrap();
        };
        // A size the config checks accept, far larger than the file's tensors: refused by this
        // check (naming the sizes), before the network is allocated. Actor (2·4096 + 4096) +
        // (4096² + 4096) + (4096·2 + 2) = 16 801 794, critic (2·4096 + 4096) + (4096² + 4096) +
        // (4096 + 1) = 16 797 697.
        write(&[4096, 4096]);
        let e = load_policy(&p).err().expect("refused").to_string();
        assert!(
            e.contains("hidden [4096, 4096]") && e.contains("33599491 parameters") && e.contains("corrupt"),
            "{e}"
        );
        // Huge sizes are refused too (by this check or by the config's own limits).
        write(&[65536, 65536]);
        let e = load_policy(&p).err().expect("refused").to_string();
        assert!(e.contains("[65536, 65536]"), "{e}");
        // 2 → 32 → 32 → (μ, logσ) 2 and → 1: (2·32 + 32) + (32·32 + 32) + (32·2 + 2) for the actor,
        // (2·32 + 32) + (32·32 + 32) + (32 + 1) for the critic.
        let spec = toy().network_spec(2, 1);
        assert_eq!(spec.param_count(), Some(96 + 1056 + 66 + 96 + 1056 + 33));
        assert_eq!(
            spec.param_count(),
            Some(ActorCritic::<f32>::zeros(&spec).unwrap().num_params() as u64)
        );
    }
}
