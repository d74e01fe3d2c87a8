behaviors:
  PipeInsertion:
    trainer_type: ppo
    hyperparameters: {batch_size: 64, buffer_size: 640, learning_rate: 3.0e-4}
    network_settings: {hidden_units: 32, num_layers: 2}
    max_steps: 1000
