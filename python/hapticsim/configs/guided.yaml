# hapticsim's guided setup: paper.yaml (the paper's Sec. 4 / Table 1 values, cited there and below)
# with four changes, each marked "guided (n):", that make the demonstration groups learn within 1M environment
# steps from one demonstration per run (benchmarks/learning.py; figures in the README):
#   1. hapticsim.distance_obs: lateral - the tip's offset from the outer pipe's axis is observed as its
#      (y, z) components instead of the paper's scalar distance, so a memoryless policy knows which way the
#      bore is (force 9, visual 259, position 3 values);
#   2. guidance.bc_pretrain_updates: 1000 - the paper's DIL initialisation as its own phase before PPO;
#   3. behavioral_cloning.steps: 0 and batch_size: 32 - BC at constant strength for the whole run
#      (ML-Agents' meaning of 0) instead of the first 10,000 steps, in minibatches of 32, so PPO refines
#      the cloned policy rather than replacing it;
#   4. 2 and 3 apply to the force group only: the visual group (behavior PipeInsertionVisual) keeps the paper's
#      BC and no pretraining. 1000 BC updates on one demonstration's 259-value observations overfit (the
#      clone succeeds in 2 % of trials and its action spread shrinks from 1 to 0.07) and PPO cannot
#      recover; with the paper's settings the visual group learns (README, learning benchmark).
# Everything else is the paper's. Unity ML-Agents trainer format: default_settings (here the paper's
# behavior) are deep-merged under every behavior; hapticsim.il.config.load_config reads it.

default_settings:                     # the paper's settings, as paper.yaml's PipeInsertion
  trainer_type: ppo                   # Table 1 "trainer: PPO"; Sec. 4 "PPO, configured as per the ML-Agents toolkit"
  hyperparameters:
    batch_size: 128                   # Table 1 "batch size 128"; Sec. 4 "a batch size of 128"
    buffer_size: 2048                 # Table 1 "buffer size 2048"; Sec. 4 "a buffer size of 2,048"
    learning_rate: 3.0e-4             # Table 1 "learning rate 0.0003"; Sec. 4 "0.0003 ..."
    learning_rate_schedule: linear    # Sec. 4 "... decreasing linearly"
    beta: 5.0e-3                      # not in the paper: ML-Agents' default
    epsilon: 0.2                      # not in the paper: ML-Agents' default
    lambd: 0.95                       # Table 1 "regularization 0.95" (the GAE lambda of ML-Agents' PPO)
    num_epoch: 3                      # Table 1 "number of epochs 3"
  network_settings:
    # Table 1 "hidden units 128", "number of hidden 2". Sec. 4 describes the generator (policy) with a
    # single hidden layer of 256 neurons instead: the paper is inconsistent; we keep Table 1's 128 x 2.
    hidden_units: 128
    num_layers: 2
    normalize: true                   # Sec. 4 "Inputs are normalized"
    vis_encode_type: simple           # Sec. 4 "a simple visual encoding"; Table 1 "visual encoder Conv_2d"
                                      # (ML-Agents' simple encoder is two Conv2d layers; unused: the 64-ray
                                      # "visual" observation is a vector)
  reward_signals:
    extrinsic:
      strength: 1.0                   # Sec. 4 "The extrinsic reward has a strength of 1.0"
      gamma: 0.99                     # Sec. 4 "and a discount factor of 0.99"; Table 1 "reward discount 0.99"
    gail:
      strength: 0.01                  # Sec. 4 "The GAIL reward signal is at 0.01 strength"
      gamma: 0.99                     # Sec. 4 "with a 0.99 discount factor"
      demo_path: demos/               # the recorded demonstrations (hapticsim-train collect)
      use_actions: true               # Sec. 4: the discriminator input is the state-action pair, 11 = 8 + 3
                                      # neurons (force group), 261 = 258 + 3 (visual group)
      network_settings:               # Sec. 4: the discriminator has "two 256-neuron hidden layers"
        hidden_units: 256
        num_layers: 2
        normalize: true               # Sec. 4 "Inputs are normalized", read as the discriminator's inputs too
                                      # (ML-Agents' default: false)
  behavioral_cloning:
    demo_path: demos/
    strength: 1.0                     # Sec. 4 "Behavioral cloning occurs ... with a strength of 1.0"
    steps: 10000                      # Sec. 4 "in the first 10,000 steps"
    samples_per_update: 0             # Sec. 4 "samples per update set to zero"
  max_steps: 5000000                  # Table 1 "total steps 5,000,000"; Sec. 4 "a maximum of 5 million steps"
                                      # (Sec. 5.1 says 10,000,000: inconsistent; we keep Table 1's 5M)
  time_horizon: 64                    # not in the paper: ML-Agents' default
  summary_freq: 12000                 # Table 1 "summary steps 12,000"; Sec. 4 "summaries every 12,000 steps"
  keep_checkpoints: 5                 # Sec. 4 "Training retains the last five checkpoints"
  checkpoint_interval: 500000         # not in the paper: ML-Agents' default

behaviors:
  PipeInsertion:                      # the force group, the RL baseline and the force baseline
    behavioral_cloning:
      steps: 0                        # guided (3): constant strength throughout (paper: 10,000)
      batch_size: 32                  # guided (3): 32 (paper: not given, ML-Agents' default = PPO's 128), so one
                                      # demonstration (~200 steps) gives 6 minibatches per epoch, not 1
  PipeInsertionVisual: {}             # guided (4): the visual group and the visual baseline, the paper's settings

hapticsim:                            # hapticsim.envs.EnvConfig fields (SI units); the rest keep EnvConfig's defaults
  obs_mode: force                     # the force group (Sec. 3.4.2: F_normal, F_friction, depth, distance = 8)
  distance_obs: lateral               # guided (1): depth, lateral y, z (paper: the scalar distance)
  condition: 1                        # Sec. 5.1 trains "with inner pipe randomization" (Sec. 5.2's distribution)
  max_episode_steps: 10000            # Table 1 "max steps 10,000"; Sec. 4 "each episode lasting 10,000 steps"
                                      # (also the MaxStep of Eq. 11)
  decision_period_ticks: 20           # not in the paper: hapticsim's 50 Hz policy over the 1 kHz haptic loop
  max_action_force_n: 50.0            # not in the paper: hapticsim's action scale (N per axis)
  # task: 6d                          # the 6-DOF task (README "The 6-DOF task"); it adds the keys
  # max_action_torque_n_m: 5.0        #   its torque action scale (N·m per axis)
  # max_initial_tilt_rad: 0.0524      #   its start tilt, uniform in [0, this] (3 deg)

guidance:                             # hapticsim's extension (hapticsim.il.config.GuidanceSettings)
  bc_pretrain_updates: 1000           # guided (2): DIL initialisation, 1000 BC updates before the first rollout
  groups:                             # guided (4): per-group overrides (hapticsim.il.config.GroupGuidance)
    visual: {behavior: PipeInsertionVisual, bc_pretrain_updates: 0}
    visual-baseline: {behavior: PipeInsertionVisual}
