//! Reinforcement-learning environments over the simulator (as Gymnasium's MuJoCo envs are over MuJoCo):
//! the NAO balancing under pushes with a policy's action added as a residual to the analytic balance
//! law. Observation, reward and termination are computed here so a batch of environments steps with no
//! Python per sub-environment. The simulator and controllers know nothing of this module.

mod config;
mod nao_env;
mod vector;

pub use config::{BaseLaw, EnvConfig, EnvKwargs, PushConfig, PushKwargs, RandomPushKwargs, Randomization, ResidualMode, ScriptedPush, SensorNoise, TaskKind, PHASE_NAMES};
pub use nao_env::{Failure, NaoEnv, RewardTerms, StepOutcome};
pub use vector::VecEnv;
