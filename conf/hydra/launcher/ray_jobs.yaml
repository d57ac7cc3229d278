# hydra-ray-launcher (the [ray] extra) with what a dvs-rg job needs: each job reserves one CPU
# per SUMO worker (the learner runs while they wait), and a job lost with its node is retried;
# with resume=auto on the command line, the retry goes on from the job's checkpoint.
# Local Ray instance by default; a cluster: hydra.launcher.ray.init.address=HOST:6379.
defaults:
  - ray

ray:
  init:
    address: null
  remote:
    num_cpus: ${env.num_workers}
    max_retries: 2
