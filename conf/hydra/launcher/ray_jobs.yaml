# hydra-ray-launcher (the [ray] extra) with what a dvs-rg job needs: each job reserves one CPU
# per SUMO worker (the learner runs while they wait), and a job lost with its node is retried;
# with resume=auto on the command line, the retry goes on from the job's checkpoint.
# Local Ray instance by default; a cluster: hydra.launcher.ray.init.address=HOST:6379.
defaults:
  - ray

ray:
  init:
    address: null
    # set, so that the launcher's own default (75 MB, for a local instance) is not: ray.init
    # refuses any object_store_memory when it joins a running cluster (ValueError)
    object_store_memory: null
  remote:
    num_cpus: ${env.num_workers}
    max_retries: 2
