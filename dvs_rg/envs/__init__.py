"""Environments: the TorchRL ``MergeEnv`` (+ transforms, ParallelEnv) and the Gymnasium one."""
