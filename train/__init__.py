"""Training and evaluation of learned policies on the uav-envs environments with stable-baselines3.

A folder of scripts run from the repository root (``python -m train.train``, ``python -m
train.evaluate_policy``, ``python -m train.plot_curve``); it needs the ``train`` extra
(``stable-baselines3``, ``torch``, ``tensorboard``) and is not installed with the package.
"""
