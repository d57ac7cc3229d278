# dvs-rg: `make train` and `make test` set everything up on a fresh machine.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: install train test test-fast verify-results teleport results tune-signal robustness-congested lint bench scaling learning reproduce robustness scenario headroom congested congested-plan paper-merge state-dependent state-dependent-peak state-dependent-peak-wide state-dependent-congested feedback clean

# torch is installed first, alone: a bare `torch` requirement pulls several GB of CUDA wheels
# from PyPI. This machine has the CPU build on disk, so pip takes it; elsewhere pass PyTorch's
# CPU index: `make install TORCH_INDEX=https://download.pytorch.org/whl/cpu`.
TORCH_INDEX ?=
# the extras installed with the package: `make install EXTRAS=test,ray` adds the Ray extra in the same pip run
EXTRAS ?= test
$(STAMP): setup.cfg pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet torch==2.13.0 $(if $(TORCH_INDEX),--index-url $(TORCH_INDEX))
	$(PY) -m pip install --quiet -e '.[$(EXTRAS)]'
	touch $(STAMP)

install: $(STAMP)

train: $(STAMP)
	$(PY) -m dvs_rg.train +experiment=rg

# Two pytest workers, each test file on one (its module fixtures are built once): the suite
# waits on SUMO and imports as much as on a core, so two overlap well on two cores. The files
# go out in the order tests/conftest.py gives them, the slowest first (xdist's default order,
# by number of tests, left the few-test, minutes-long files to the end). The 25 slowest tests
# are listed at the end, so that a CI log says where its minutes went. Three workers on two cores
# took longer: 22.4 min against 20.5 with two trainings beside (the Ray tests' local cluster
# starved past their timeouts), and 17.1 against 15.8 with one (both passed, 800 tests).
TEST_WORKERS ?= 2
test: $(STAMP)
	$(VENV)/bin/ruff check .
	$(PY) -m pytest -n $(TEST_WORKERS) --dist loadfile --no-loadscope-reorder --durations=25

# The tests that start no SUMO in their own process (454 of 799 now; the same set took 10 min in one
# pytest process beside a training): SUMO's entry points raise there, as `make test` makes them raise
# for a test not marked `sumo` (by tests/conftest.py SUMO_MODULES or its own mark), so a test that
# needs SUMO and is not marked fails in both rather than passes slowly. Trainings they run as
# commands may start SUMO.
test-fast: $(STAMP)
	$(VENV)/bin/ruff check .
	DVS_RG_NO_SUMO=1 $(PY) -m pytest -n $(TEST_WORKERS) --dist loadfile --no-loadscope-reorder -m "not sumo"

# Do the committed results reproduce at today's code? One row of every method of every
# evaluation folder in benchmarks/results, drawn at random (the draw's seed is printed), is
# rerun and compared with its committed row (python -m dvs_rg.verify; --per-method K for more).
# Its fast slice is in make test (tests/test_verify.py). On 2026-12-18 all 14 folders passed:
# 117 episodes, 22 min here in three parts beside other work (about 10 min alone).
verify-results: $(STAMP)
	$(PY) -m dvs_rg.verify --jobs 2

lint: $(STAMP)
	$(VENV)/bin/ruff check .

# $(call need_runs,RUN_FOLDERS,WHAT_MAKES_THEM): stop with a message, before anything is
# written, unless every run folder holds its checkpoint.pt. Committed results are
# regenerated whole or not at all: a table of fewer runs would replace the committed one.
need_runs = missing=; for r in $(1); do test -f $$r/checkpoint.pt || missing="$$missing $$r"; done; \
	if [ -n "$$missing" ]; then \
		echo "make $@: no checkpoint.pt in$$missing" >&2; \
		echo "make $@: these runs are made by $(2); no results were written" >&2; exit 1; fi

# Regenerates the committed records in benchmarks/results/ (--force: a benchmark run by hand
# refuses to overwrite a committed record; --out DIR writes elsewhere).
bench: $(STAMP)
	$(PY) -m benchmarks.env_overhead --force
	$(PY) -m benchmarks.reset --force
	$(PY) -m benchmarks.parallel --force
	$(PY) -m benchmarks.train_iteration --force
	$(PY) -m benchmarks.worker_faults --force
	$(PY) -m benchmarks.error_latency --force
	$(PY) -m benchmarks.worker_start --force

# The scaling record (benchmarks/results/scaling.json) needs Ray: the [ray] extra is installed first.
scaling: $(STAMP)
	$(PY) -m pip install --quiet -e '.[ray]'
	$(PY) -m benchmarks.scaling --force

# DVS-RG and DVS-PPO, 3 seeds each with the defaults (~35 min of training and ~15 min of
# evaluation alone on 2 cores), then their
# learning curves and a Table II with paired differences on 24 test seeds against no
# control, DVS-Rule and the headroom study's best fixed plan on the paper's merge
# (benchmarks/results/headroom/summary.md); results in benchmarks/results/learning/. The
# runs are make reproduce's own rg and ppo runs (the same experiments and seeds): trained
# once, committed and archived in $(REPRO_TRAINING), finished ones skipped.
LEARNING := benchmarks/results/learning
LEARNING_SEEDS := $(shell seq 20001 20024)
REPRO_TRAINING := benchmarks/results/reproduction/training
LEARNING_RUNS := $(foreach e,rg ppo,$(foreach s,0 1 2,$(REPRO_TRAINING)/$(e)_seed$(s)))
PAPER_PLAN := 14.69,15.11,30.64,23.21,30.26
learning: $(STAMP)
	$(PY) -m dvs_rg.train -m +experiment=rg,ppo seed=0,1,2 resume=auto hydra.sweep.dir=$(REPRO_TRAINING) logger.progress=false
	@$(call need_runs,$(LEARNING_RUNS),the training sweep of make learning)
	$(PY) -m dvs_rg.archive $(LEARNING_RUNS)
	$(PY) -m dvs_rg.report $(LEARNING_RUNS) --out $(LEARNING)
	$(PY) -m dvs_rg.evaluate $(LEARNING_RUNS) --out $(LEARNING)/eval --jobs 2 --seeds $(LEARNING_SEEDS) \
		--fixed $(PAPER_PLAN)

# Every learned method (rg, ppo, td3, ddpg, td3lvsl, and rg_signal: DVS-RG with issue 20's
# settings) for seeds 0-2 (18 runs, ~2.2 h alone here), then every method on the 24 test seeds
# (480 episodes, ~30 min alone; episodes already in its journal are reused), paired against
# No-VSL: benchmarks/results/reproduction/ (comparison.md: the paper's Table II beside ours).
# Re-running skips finished runs and continues stopped ones (resume=auto).
reproduce: $(STAMP)
	$(PY) -m benchmarks.reproduce

# robustness-congested: the shipped DVS-RG policies of the congested preset, DVS-Rule and no
# control, without faults and at 30 % dropout on the 24 test seeds (~40 min here;
# benchmarks/results/robustness_congested/). robustness: DVS-RG, DVS-PPO (the make-reproduce
# runs), DVS-Rule and no control on the paper's merge under sensor faults: none, 10 % and 30 %
# dropout, frozen detectors (benchmarks/results/robustness/); it stops with a message,
# writing nothing, unless all six runs are there (committed in $(REPRO_TRAINING)).
ROBUSTNESS_RUNS := $(LEARNING_RUNS)
robustness-congested: $(STAMP)
	$(PY) -m dvs_rg.evaluate --policy policies/lanedrop_eidm/rg_seed0.pt policies/lanedrop_eidm/rg_seed1.pt \
		policies/lanedrop_eidm/rg_seed2.pt --seeds $(LEARNING_SEEDS) --faults none dropout30 --jobs 2 \
		--out benchmarks/results/robustness_congested
robustness: $(STAMP)
	@$(call need_runs,$(ROBUSTNESS_RUNS),make reproduce)
	$(PY) -m dvs_rg.evaluate $(ROBUSTNESS_RUNS) \
		--out benchmarks/results/robustness \
		--faults none dropout10 dropout30 frozen --jobs 2

# The headroom study: what a controller that does not learn can gain on each scenario preset
# (python -m dvs_rg.headroom; benchmarks/results/headroom/). Episodes and Optuna studies are
# kept there, so re-running only reads them back; `rm -r $(HEADROOM)` redoes it (~4 h on
# 2 cores). These are the commands, in the order, that made the committed results. The
# open-loop searches are dvs_rg.studies.search.box_search (every corner, a Sobol design, then
# --fixed/--piecewise CMA-ES trials); every preset's fixed row is made by it (the lines with
# `--kinds fixed` after the screens: 2^lanes corners, or 32 for merge_eidm_wide's 15 lanes
# grouped by position, 16 Sobol, 24 CMA-ES; lanedrop's piecewise plan: 16 corners, 32 Sobol,
# 32 CMA-ES). A screen's shorter search asks the same first points, so the last line of a
# row's kind and objective makes its row and the screens before it read their episodes back.
HEADROOM := benchmarks/results/headroom
HEADROOM_RUN := --out $(HEADROOM) --jobs 2 --val-seeds 10001 10002 10003 10004 10005 10006
HEADROOM_SCREEN := $(HEADROOM_RUN) --objectives efficiency --kinds fixed feedback per_seed \
	--fixed 16 --feedback 8 --per-seed-seeds 2 --per-seed-evals 8
headroom: $(STAMP)
	$(PY) -m dvs_rg.headroom lanedrop $(HEADROOM_SCREEN)
	$(PY) -m dvs_rg.headroom lanedrop $(HEADROOM_RUN) --objectives efficiency --kinds piecewise feedback \
		--piecewise 12 --feedback 16
	$(PY) -m dvs_rg.headroom lanedrop $(HEADROOM_RUN) --objectives safety --kinds fixed feedback --fixed 16 --feedback 8
	$(PY) -m dvs_rg.headroom lanedrop_eidm $(HEADROOM_SCREEN)
	$(PY) -m dvs_rg.headroom lanedrop_eidm $(HEADROOM_RUN) --objectives efficiency --kinds fixed
	$(PY) -m dvs_rg.headroom paper $(HEADROOM_SCREEN) --kinds fixed
	$(PY) -m dvs_rg.headroom paper $(HEADROOM_RUN) --objectives efficiency --kinds fixed
	$(PY) -m dvs_rg.headroom lanedrop $(HEADROOM_SCREEN) --kinds per_seed
	$(PY) -m dvs_rg.headroom merge_eidm $(HEADROOM_SCREEN)
	$(PY) -m dvs_rg.headroom merge_eidm merge_busy merge_eidm_wide lanedrop $(HEADROOM_RUN) --objectives efficiency --kinds fixed
	$(PY) -m dvs_rg.headroom lanedrop $(HEADROOM_RUN) --objectives safety --kinds fixed
	$(PY) -m dvs_rg.headroom lanedrop $(HEADROOM_RUN) --objectives efficiency --kinds piecewise
	$(PY) -m dvs_rg.headroom lanedrop_eidm_incident lanedrop_eidm_levels --out $(HEADROOM) --jobs 2 --baseline-only

# DVS-RG and DVS-PPO on the congested preset (lanedrop_eidm), 3 training seeds of 300
# episodes each (~20 min a run on 2 cores; finished runs are skipped), then them, the
# shipped DVS-TD3 policies (TD3's code is unchanged since they were trained), No-VSL,
# DVS-Rule, lane MTFC and the best constant plan on 24 test seeds, paired against No-VSL:
# benchmarks/results/congested/ and policies/lanedrop_eidm/. Retrain DVS-TD3 as well with
# `python -m benchmarks.congested` (all three learners, ~12 min a TD3 run).
congested: $(STAMP)
	$(PY) -m benchmarks.congested --stage train --experiments rg_congested ppo_congested
	$(PY) -m benchmarks.congested --stage evaluate --experiments rg_congested ppo_congested \
		--policy policies/lanedrop_eidm/td3_seed0.pt policies/lanedrop_eidm/td3_seed1.pt policies/lanedrop_eidm/td3_seed2.pt

# Issue 35 on the congested preset: DVS-RG and DVS-PPO started as the whole-box plan, a
# residual around it (rg_congested_plan, ppo_congested_plan: 300 episodes a run, ~20-60 min
# here), 3 training seeds each, then their best.pt on the 24 test seeds against No-VSL, lane
# MTFC and the plan, with each run's state's value: benchmarks/results/congested_plan/ and
# policies/lanedrop_eidm/{rg,ppo}_plan_seed<k>.pt.
congested-plan: $(STAMP)
	$(PY) -m benchmarks.congested --runs benchmarks/results/congested_plan/training \
		--out benchmarks/results/congested_plan --experiments rg_congested_plan ppo_congested_plan --keep-episodes

# Do issue 20's congested PPO settings hold? A 6-trial Optuna study on the validation seeds,
# each trial trained on training seeds 0 and 1 and scored by their mean, 180 training
# episodes a run (10-30 min each here, ~4 h in all): the first trial is the settings
# themselves, and they stayed its best. Resumable across sessions: the study and its archived
# trial runs are committed in benchmarks/results/tuning/ppo_signal_2seeds/ (a rerun of the
# finished study does nothing). Its one-seed predecessor, benchmarks/results/tuning/ppo_signal/,
# picked values that failed on seed 1.
TUNE_SIGNAL := benchmarks/results/tuning/ppo_signal_2seeds
tune-signal: $(STAMP)
	$(PY) -m dvs_rg.tune conf/tune/ppo_signal.yaml +experiment=rg_congested --out $(TUNE_SIGNAL) \
		--trials 6 --episodes 180 --training-seeds 0 1

# DVS-RG with the congested settings on the paper's merge: make reproduce's three rg_signal
# runs (trained there if missing, ~15 min each here; committed in $(REPRO_TRAINING)), then
# the 24 test seeds with No-VSL, DVS-Rule and lane MTFC (benchmarks/results/paper_merge/)
paper-merge: $(STAMP)
	$(PY) -m benchmarks.paper_merge --runs $(REPRO_TRAINING)

# Teleporting, measured: Table II and the congested preset's DVS-RG under SUMO's default
# time_to_teleport (300 s) beside the committed tables (-1); benchmarks/results/teleport/
teleport: $(STAMP)
	$(PY) -m benchmarks.teleport

# Does the best plan depend on the traffic? (benchmarks/results/state_dependent/, ~40 min)
state-dependent: $(STAMP)
	$(PY) -m benchmarks.state_dependent lanedrop_eidm_incident

# Does reading the traffic pay? The feedback study on the peak preset: constant, clock,
# switch and oracle fitted on 4 validation seeds, scored on 24 test seeds (~1.5 h here)
state-dependent-peak: $(STAMP)
	$(PY) -m benchmarks.state_dependent lanedrop_eidm_peak --validation 4 --sobol 4 --cmaes 8

# The same study on the preset where feedback pays: a 3-hour window whose peak starts
# anywhere in its first 100 min (lanedrop_eidm_peak_wide; ~1.5 h here)
state-dependent-peak-wide: $(STAMP)
	$(PY) -m benchmarks.state_dependent lanedrop_eidm_peak_wide --validation 4 --sobol 4 --cmaes 8

# The same study on the congested preset, whose one demand schedule leaves the oracle nothing
# to know: the headroom study's whole-box plan as the constant plan (every lanedrop_eidm
# table's), the clock and the switch fitted around it on its 6 validation seeds, scored on
# the 24 test seeds
state-dependent-congested: $(STAMP)
	$(PY) -m benchmarks.state_dependent lanedrop_eidm --constant headroom --validation 6 --sobol 8 --cmaes 16

# DVS-RG, DVS-PPO and DVS-TD3 on that preset (rg_feedback, ppo_feedback, td3_feedback: 400
# episodes a run, ~1.3 h a PPO run here; the PPO learners post a residual around the study's
# switch), 3 training seeds each, then their best.pt on the
# 24 test seeds against the feedback study's constant, clock, switch, oracle and lane MTFC,
# their state's value and time to solution: benchmarks/results/feedback/ and
# policies/lanedrop_eidm_peak_wide/.
feedback: $(STAMP)
	$(PY) -m benchmarks.feedback --runs benchmarks/results/feedback/training --keep-episodes

# Every committed result, one study after another (docs/RESULTS.md). Each is resumable:
# finished runs, episodes and searches are kept, so stopping and rerunning loses nothing and
# a rerun on current results changes no file. Here (2 cores, everything serial; from the
# runs of 2026-12-18 for the first three): reproduce ~2.7 h (18 training runs ~2.2 h, evaluation
# ~30 min), learning ~15 min after reproduce (its runs are reproduce's rg and ppo runs),
# robustness ~15 min (+40 min congested), congested ~2.5 h, headroom ~4 h, paper-merge
# ~1 h, state-dependent ~40 min: about 12 h in all. What fans out on Ray: the training sweeps
# (-m hydra/launcher=ray_jobs: one job per run) and every evaluation and headroom episode
# (--ray), so on a cluster the wall time is about the longest single run.
results: reproduce learning robustness robustness-congested congested headroom paper-merge state-dependent state-dependent-peak state-dependent-peak-wide state-dependent-congested

scenario: $(STAMP)
	$(PY) -m dvs_rg.scenario build --seed 0 --out build/merge

clean:
	rm -rf build outputs multirun .pytest_cache
