//! A batch of environments stepped in parallel on a thread pool (as EnvPool does), with Gymnasium's
//! next-step autoreset: the step after an episode ends resets that sub-environment and returns its
//! first observation with reward 0.

use super::config::{EnvConfig, RandomPushKwargs};
use crate::spec::SpecError;
use super::nao_env::{NaoEnv, StepOutcome};
use rayon::prelude::*;

/// One sub-environment's step with `a`, or its next-step autoreset if its episode ended at the last one.
fn step_or_reset(env: &mut NaoEnv, a: &[f32]) -> Result<StepOutcome, String> {
    if env.is_done() {
        env.reset(None, None)?;
        return Ok(StepOutcome::default());
    }
    env.step(a)
}

pub struct VecEnv {
    pub envs: Vec<NaoEnv>,
    pool: rayon::ThreadPool,
    /// Copies of sub-environments kept by [`VecEnv::save`].
    saved: Vec<NaoEnv>,
}

impl VecEnv {
    /// `n` environments of `config` on `threads` worker threads (0: all cores).
    pub fn new(config: EnvConfig, n: usize, threads: usize) -> Result<VecEnv, String> {
        if n == 0 {
            return Err("num_envs must be at least 1".into());
        }
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().map_err(|e| e.to_string())?;
        let first = NaoEnv::new(config)?;
        let envs = vec![first; n];
        Ok(VecEnv { envs, pool, saved: Vec::new() })
    }

    pub fn len(&self) -> usize {
        self.envs.len()
    }

    pub fn is_empty(&self) -> bool {
        self.envs.is_empty()
    }

    pub fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }

    /// [`NaoEnv::set_random_pushes`] on every sub-environment (all or none: the keywords are checked once).
    pub fn set_random_pushes(&mut self, k: &RandomPushKwargs) -> Result<(), SpecError> {
        let pushes = self.envs[0].config.with_random_pushes(k)?.pushes;
        for e in &mut self.envs {
            e.config.pushes.clone_from(&pushes);
        }
        Ok(())
    }

    /// Resets every sub-environment; sub-environment `i` is seeded `seed + i` when a seed is given.
    pub fn reset(&mut self, seed: Option<u64>) -> Result<(), String> {
        let results: Vec<Result<(), String>> = self.pool.install(|| {
            self.envs.par_iter_mut().enumerate().map(|(i, e)| e.reset(seed.map(|s| s.wrapping_add(i as u64)), None).map(|_| ())).collect()
        });
        results.into_iter().collect()
    }

    /// Steps every sub-environment with its row of `actions` (`len × action_dim`, row-major); a
    /// sub-environment whose episode ended at the previous step is reset instead.
    pub fn step(&mut self, actions: &[f32]) -> Result<Vec<StepOutcome>, String> {
        let dim = self.envs[0].action_dim();
        if actions.len() != dim * self.envs.len() {
            return Err(format!("actions must have shape ({}, {dim}), got {} numbers", self.envs.len(), actions.len()));
        }
        let results: Vec<Result<StepOutcome, String>> = self.pool.install(|| {
            self.envs
                .par_iter_mut()
                .zip(actions.par_chunks(dim))
                .map(|(env, a)| step_or_reset(env, a))
                .collect()
        });
        results.into_iter().collect()
    }

    /// Steps only the sub-environments `ids` (distinct indices), row `k` of `actions` (`ids.len() ×
    /// action_dim`) going to `ids[k]`, as EnvPool's `step(action, env_id)` does; the others do not move.
    /// Returns the outcomes in `ids` order. Each sub-environment's trajectory is the same whichever others
    /// step beside it.
    pub fn step_some(&mut self, ids: &[usize], actions: &[f32]) -> Result<Vec<StepOutcome>, String> {
        let dim = self.envs[0].action_dim();
        let n = self.envs.len();
        if actions.len() != dim * ids.len() {
            return Err(format!("actions must have shape ({}, {dim}), got {} numbers", ids.len(), actions.len()));
        }
        let mut slots: Vec<Option<&mut NaoEnv>> = self.envs.iter_mut().map(Some).collect();
        let mut chosen: Vec<&mut NaoEnv> = Vec::with_capacity(ids.len());
        for &i in ids {
            let slot = slots.get_mut(i).ok_or_else(|| format!("sub-environment index {i} out of range for {n} environments"))?;
            chosen.push(slot.take().ok_or_else(|| format!("env_ids must be distinct: {i} appears twice"))?);
        }
        let results: Vec<Result<StepOutcome, String>> = self.pool.install(|| {
            chosen
                .into_par_iter()
                .zip(actions.par_chunks(dim))
                .map(|(env, a)| step_or_reset(env, a))
                .collect()
        });
        results.into_iter().collect()
    }

    /// Resets sub-environment `i` now (seeded when `seed` is given, else continuing its stream; `pushes`
    /// as in [`NaoEnv::reset`]) and cancels its pending next-step reset.
    pub fn reset_one(&mut self, i: usize, seed: Option<u64>, pushes: Option<Vec<super::ScriptedPush>>) -> Result<(), String> {
        let n = self.envs.len();
        let env = self.envs.get_mut(i).ok_or_else(|| format!("sub-environment index {i} out of range for {n} environments"))?;
        env.reset(seed, pushes)?;
        Ok(())
    }

    /// Keeps a copy of sub-environment `i` as it is now (its whole state: simulator, controller, task,
    /// random streams, episode clock) and returns its handle for [`VecEnv::restore`].
    pub fn save(&mut self, i: usize) -> Result<usize, String> {
        let n = self.envs.len();
        let env = self.envs.get(i).ok_or_else(|| format!("sub-environment index {i} out of range for {n} environments"))?;
        self.saved.push(env.clone());
        Ok(self.saved.len() - 1)
    }

    /// Puts copy `handle` into sub-environment `i` (which continues it exactly as the saved one would
    /// have), with `pushes` as the rest of its push schedule when given.
    pub fn restore(&mut self, handle: usize, i: usize, pushes: Option<Vec<super::ScriptedPush>>) -> Result<(), String> {
        let (n, m) = (self.envs.len(), self.saved.len());
        let copy = self.saved.get(handle).ok_or_else(|| format!("no saved environment {handle} ({m} saved)"))?;
        let env = self.envs.get_mut(i).ok_or_else(|| format!("sub-environment index {i} out of range for {n} environments"))?;
        let mut copy = copy.clone();
        if let Some(p) = pushes {
            copy.set_scripted_pushes(p)?;
        }
        *env = copy;
        Ok(())
    }

    /// Drops every saved copy.
    pub fn clear_saved(&mut self) {
        self.saved.clear();
    }

    /// Resets now, in parallel, the sub-environments whose episode ended at the last step (instead of at
    /// their next step: same-step autoreset, as Stable-Baselines3 expects); returns their indices.
    pub fn reset_done(&mut self) -> Result<Vec<usize>, String> {
        let done: Vec<usize> = (0..self.envs.len()).filter(|&i| self.envs[i].is_done()).collect();
        let results: Vec<Result<(), String>> = self.pool.install(|| {
            self.envs.par_iter_mut().filter(|env| env.is_done()).map(|env| env.reset(None, None).map(|_| ())).collect()
        });
        results.into_iter().collect::<Result<(), String>>()?;
        Ok(done)
    }

    /// Which sub-environments reset at their next step (their episode ended at the last one).
    pub fn pending_resets(&self) -> Vec<bool> {
        self.envs.iter().map(|e| e.is_done()).collect()
    }

    /// The observations, row-major (`len × obs_dim`).
    pub fn observations(&self, out: &mut Vec<f32>) {
        out.clear();
        for e in &self.envs {
            out.extend_from_slice(e.observation());
        }
    }
}
