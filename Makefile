# The README's two commands: `make demo` and `make test`. Both install the Debian
# packages the project needs first (scripts/install-deps.sh, quick when present).
JOBS ?= $(shell nproc)
BUILD := build/release
CLI := $(BUILD)/apps/cli/apprentice

.PHONY: all deps build test demo bench eval asan format format-check install clean

all: build

deps:
	@bash scripts/install-deps.sh

build: deps
	@cmake --preset release >/dev/null
	@cmake --build --preset release -j $(JOBS)

test: build
	@ctest --preset release -j $(JOBS)

# The main job: seed 003 programming by demonstration on the built-in
# demonstrator (generate → train → evaluate → report), under build/demo/.
demo: build
	@bash scripts/demo.sh $(CLI)

# The evaluation tables of docs/results.md on ../shared/data (skips absent datasets),
# then seed 000's experiments on the built-in demonstrator (and JIGSAWS when present).
eval: build
	@bash scripts/eval.sh $(CLI)
	@bash scripts/eval-seed000.sh $(CLI)

bench: build
	@bash scripts/install-deps.sh --bench
	@bash bench/csv.sh $(BUILD)
	@bash bench/hmm.sh /tmp/hmm_bench_workloads $(BUILD)
	@bash bench/signal.sh $(BUILD)
	@bash bench/pbd.sh $(BUILD)
	@bash bench/classify.sh $(BUILD)
	@bash bench/hhmm.sh $(BUILD)
	@bash bench/assist.sh $(BUILD)

asan: deps
	@cmake --preset asan >/dev/null
	@cmake --build --preset asan -j $(JOBS)
	@ctest --preset asan -j $(JOBS)

format:
	@git ls-files '*.h' '*.cc' | xargs clang-format -i

format-check:
	@git ls-files '*.h' '*.cc' | xargs clang-format --dry-run --Werror

install: build
	@cmake --install $(BUILD) --prefix $(or $(PREFIX),/usr/local)

clean:
	@rm -rf build
