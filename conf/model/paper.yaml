# The paper's Fig. 2 navigator tower (authors' layer sizes) and the authors' adversary MLP.
defaults:
  - model_schema
  - _self_

conv_channels: 32
conv1_kernel: 5
conv1_stride: 2
conv1_padding: 1
conv2_kernel: 3
conv2_stride: 2
conv2_padding: 1
lidar_fc: 256
hidden: 128
init_log_std: 0.0
adversary_network: mlp
adversary_hidden: 128
adversary_layers: 2
# "auto": bf16 autocast of the LIDAR trunk where the CPU runs bf16 natively (AVX512-BF16/AMX:
# 1.5x the training frames/s, session 37), fp32 elsewhere; "fp32" / "bf16" force one (see
# model_schema.py). The recipes that reproduce shipped policies pin fp32 (conf/experiment/).
precision: auto
# Asymmetric actor-critic: the navigator critic also reads the privileged state (adversarial games).
privileged_critic: false
# A ceiling row, never a robot: the navigator actor also reads every other agent's exact position
# and velocity (evaluation only; navrl-export refuses it).
privileged_actor: false
