# Front door of tapcolumn. `make run` and `make test` install what they need (apt liggghts,
# a .venv with pinned requirements), idempotently, then do their job.
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
CONFIG ?= config.yaml
CORES ?= 2
STAMP := $(VENV)/.installed
# rules call `tapcolumn` and `snakemake` from the venv
export PATH := $(abspath $(BIN)):$(PATH)

.PHONY: run test test-quick figures paper docs-tables reproduction-piece study-piece lint format bench engine venv clean-results report

$(STAMP): requirements.txt pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV) || { rm -rf $(VENV); \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq python3-venv >/dev/null && \
	  $(PYTHON) -m venv $(VENV); }
	$(BIN)/pip install --quiet --disable-pip-version-check -r requirements.txt
	$(BIN)/pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation -e .
	touch $(STAMP)

venv: $(STAMP)

# LIGGGHTS 3.8.0 from Debian; apt runs only when the binary is missing.
engine:
	@command -v liggghts >/dev/null || { \
	  echo "installing Debian package liggghts"; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq liggghts >/dev/null; }

# Debian SLURM + munge for the `slurm` tests (tests/slurm_cluster.py); apt runs only when missing.
.PHONY: slurm-deps
slurm-deps:
	@bash tests/install_slurm.sh

run: venv engine
	$(BIN)/snakemake --profile workflow/profiles/default --configfile $(CONFIG) --cores $(CORES)

report: venv
	$(BIN)/snakemake --profile workflow/profiles/default --configfile $(CONFIG) --report results/report.zip

# every figure from the stored tables (results/<run>/taps.parquet, steps.parquet): no engine runs
figures: venv
	$(BIN)/snakemake figures --profile workflow/profiles/default --cores $(CORES) \
	  --configfile $(CONFIG) --config from_tables=true

# every figure of the reproduction from its stored tables (data/reproduction, tapcolumn.stored;
# docs/reproduction.md): no engine runs; the figures land in results/reproduction/figures/ and
# the claims table in results/reproduction/claims.md
# the same from the Box2D run of the design: make paper PAPER_RUN=reproduction_box2d
PAPER_RUN ?= reproduction
PAPER_DATA ?= data/$(PAPER_RUN)
# (Fig. 5's claims read the setting of the engine that made the stored copy: its origin.yaml)
paper: venv
	$(BIN)/snakemake paper --profile workflow/profiles/default --cores $(CORES) \
	  --configfile config/reproduction.yaml --config run=$(PAPER_RUN) from_tables=$(PAPER_DATA)

# docs/reproduction.md's stored-scenes and claims tables from the stored copies (after storing
# a piece; tests/test_stored.py fails while the page shows other numbers)
docs-tables: venv
	$(BIN)/tapcolumn docs-tables

# one piece of the reproduction, the scenes of one width (WIDTH=1.28, or a list [1.28,1.48]):
# its chains, its tables, then its tables merged into data/reproduction (hours at H >= 1.78:
# docs/reproduction.md); MU=0.5 keeps one friction of that width, INSTANCES=0-9 those instances
# of its scenes (a long scene stored in pieces, one session each). GROUP=2 (with INSTANCES=a-b)
# runs and stores the instances two at a time, so a stop loses at most one group's chains.
# ENGINE=box2d: the same with the paper's method (run reproduction_box2d, data/reproduction_box2d).
# Resumable: a stopped piece re-runs only its unfinished segments
WIDTH ?= 1.28
ENGINE ?= liggghts
PIECE_RUN = $(if $(filter box2d,$(ENGINE)),reproduction_box2d,reproduction)
SNAKEMAKE ?= $(BIN)/snakemake
TAPCOLUMN ?= $(BIN)/tapcolumn
reproduction-piece: venv engine
	@set -e; groups="$(INSTANCES)"; \
	if [ -n "$(GROUP)" ]; then \
	  case "$(GROUP)" in ''|*[!0-9]*|0) echo "GROUP=$(GROUP): not a whole number >= 1" >&2; exit 2;; esac; \
	  case "$(INSTANCES)" in [0-9]*-[0-9]*) ;; \
	    *) echo "GROUP=$(GROUP) needs INSTANCES=a-b (INSTANCES=$(INSTANCES))" >&2; exit 2;; esac; \
	  first=$${groups%-*}; last=$${groups#*-}; groups=; \
	  for ((i = first; i <= last; i += $(GROUP))); do \
	    j=$$((i + $(GROUP) - 1)); groups="$$groups $$i-$$((j < last ? j : last))"; \
	  done; \
	fi; \
	for group in $${groups:-all}; do \
	  only=$$([ "$$group" = all ] || echo "only_instances=$$group"); \
	  set -x; \
	  $(SNAKEMAKE) tables --profile workflow/profiles/default --cores $(CORES) \
	    --configfile config/reproduction.yaml --config engine=$(ENGINE) run=$(PIECE_RUN) \
	    only_widths=$(WIDTH) $(if $(MU),only_mu=$(MU)) $$only; \
	  $(TAPCOLUMN) store-tables --results results/$(PIECE_RUN) --data data/$(PIECE_RUN); \
	  { set +x; } 2>/dev/null; \
	done

# the missing pours of a pour study of the design (STUDY=fig5_pours: Fig. 5's steady states),
# then its tables copied to data/studies/ (`tapcolumn remaining` lists what is left); resumable:
# a cell's cache starts from the stored pours (a fresh clone re-runs none of them), every
# finished pour is cached, a stopped cell re-runs only its missing pours
STUDY ?= fig5_pours
study-piece: venv engine
	$(BIN)/python -m tapcolumn.studies seed-cache $(STUDY)
	$(SNAKEMAKE) $(STUDY) --profile workflow/profiles/default --cores $(CORES)
	$(BIN)/python -m tapcolumn.studies store $(STUDY)

# everything: engine, workflow and SLURM tests included (CI runs this via .ci/run)
test: venv engine slurm-deps
	$(BIN)/python -m pytest tests --durations=30

test-quick: venv
	$(BIN)/python -m pytest tests -m "not engine and not workflow and not slurm and not lammps and not slow"

lint: venv
	$(BIN)/ruff check analysis tapcolumn tests benchmarks workflow/scripts
	$(BIN)/ruff format --check analysis tapcolumn tests benchmarks workflow/scripts
	$(BIN)/snakefmt --check Snakefile workflow/rules

format: venv
	$(BIN)/ruff format analysis tapcolumn tests benchmarks workflow/scripts
	$(BIN)/ruff check --fix analysis tapcolumn tests benchmarks workflow/scripts
	$(BIN)/snakefmt Snakefile workflow/rules

bench: venv engine
	$(BIN)/snakemake engine_speed --profile workflow/profiles/default --cores $(CORES)

clean-results:
	rm -rf results .snakemake
