# potholed: build, test and benchmark.  Plain make (STYLE.md): objects under
# build/, header dependencies through -MMD, one WARN variable, and
# SANITIZE=address,undefined for a sanitizer build in build/sanitize/.

CC      ?= cc
ifeq ($(origin CC),default)
CC      := cc
endif
WARN    := -Wall -Wextra -Werror -Wshadow -Wstrict-prototypes \
           -Wmissing-prototypes -Wpointer-arith -Wformat=2 \
           -Wno-format-truncation
CSTD    := -std=c11 -D_DEFAULT_SOURCE -D_POSIX_C_SOURCE=200809L
OPT     ?= -O2 -g
CFLAGS  ?=
LDFLAGS ?=
LIBS    := -lmicrohttpd -lgsl -llapacke -llapack -lblas -lcrypto -lz -lm \
           -ldl -lpthread

ifdef SANITIZE
BUILD   := build/sanitize
export LSAN_OPTIONS := suppressions=$(CURDIR)/tests/lsan.supp
export UBSAN_OPTIONS := print_stacktrace=1:halt_on_error=1
SANFLAGS := -fsanitize=$(SANITIZE) -fno-omit-frame-pointer \
            -fno-sanitize-recover=all
else
BUILD   := build
SANFLAGS :=
endif

ALL_CFLAGS  = $(CSTD) $(WARN) $(OPT) $(SANFLAGS) -Iinclude -Isrc -MMD -MP \
              $(CFLAGS)
ALL_LDFLAGS = $(SANFLAGS) $(LDFLAGS)

# The layers (docs/architecture.md): everything but the command line's
# main is a library shared by the binary, the tests, the fuzzers and the
# benchmark.  A layer's files are found by wildcard, so a new file needs no
# line here.
LAYERS  := engine json pipeline server server/handlers cli
LIB_SRC := $(filter-out src/cli/main.c,$(foreach d,$(LAYERS),$(wildcard src/$(d)/*.c)))
LIB_OBJ := $(LIB_SRC:%.c=$(BUILD)/%.o)

BIN      := $(BUILD)/potholed
# Tests by kind, one Criterion binary each (docs/testing.md): unit (no
# process, no socket), e2e (spawns the command line), oracle (the
# time-domain integrator against the engine), integration (a live daemon),
# and contract (run last, on what the others recorded).
TEST_KINDS := unit e2e oracle integration
TEST_COMMON := $(wildcard tests/common/*.c)
TEST_SRC_unit := $(wildcard tests/unit/*.c)
TEST_SRC_e2e := $(wildcard tests/e2e/*.c)
TEST_SRC_oracle := $(wildcard tests/oracle/*.c)
TEST_SRC_integration := $(wildcard tests/integration/*.c)
TEST_SRC := $(TEST_COMMON) $(foreach k,$(TEST_KINDS),$(TEST_SRC_$(k)))
TEST_OBJ := $(TEST_SRC:%.c=$(BUILD)/%.o)
TEST_BINS := $(TEST_KINDS:%=$(BUILD)/potholed-%)
BENCH_BIN := $(BUILD)/potholed-bench
# The contract suite runs last, on what the other suites recorded.
CONTRACT_BIN := $(BUILD)/potholed-contract
CONTRACT_LOG := $(abspath $(BUILD))/contract.jsonl
NODE_TOOLS := tools/node_modules/.installed

SHARED_CHECK := ../shared/check-paper.py

.PHONY: all test check deps bench format clean run image image-test \
        deploy-check

all: $(BIN)

$(BUILD)/%.o: %.c
	@mkdir -p $(dir $@)
	$(CC) $(ALL_CFLAGS) -c $< -o $@

$(BUILD)/gen/%.o: $(BUILD)/gen/%.c
	$(CC) $(ALL_CFLAGS) -c $< -o $@

# openapi.yaml, embedded in the binary for GET /openapi.yaml.
$(BUILD)/gen/openapi.c: openapi.yaml scripts/embed.py
	@mkdir -p $(dir $@)
	python3 scripts/embed.py openapi.yaml potholed_openapi > $@

# The dashboard (GET /): web/ bundled by esbuild with uPlot (both pinned in
# tools/package-lock.json) into one JS and one CSS file, then embedded with
# the page and its icon, each file under a name that carries its hash.
WEB_SRC := $(wildcard web/src/*.js web/src/*.css)
WEB_OUT := $(BUILD)/web
# PREBUILT_WEB=DIR takes app.js and app.css from DIR instead: the image's
# build stage gets them from the host (scripts/image.sh), which has the
# npm registry; the builder may not (its TLS chain, a proxy, no network).
ifdef PREBUILT_WEB
$(WEB_OUT)/app.js: $(PREBUILT_WEB)/app.js $(PREBUILT_WEB)/app.css
	@mkdir -p $(dir $@)
	cp $(PREBUILT_WEB)/app.js $(PREBUILT_WEB)/app.css $(WEB_OUT)/
else
$(WEB_OUT)/app.js: $(WEB_SRC) $(NODE_TOOLS)
	@mkdir -p $(dir $@)
	NODE_PATH=tools/node_modules tools/node_modules/.bin/esbuild \
	    web/src/main.js --bundle --minify --format=iife --target=es2020 \
	    --outdir=$(WEB_OUT) --entry-names=app --log-level=warning
endif
$(BUILD)/gen/assets.c: $(WEB_OUT)/app.js web/index.html web/icon.svg \
                      scripts/embed-assets.py
	@mkdir -p $(dir $@)
	python3 scripts/embed-assets.py web/index.html app.js=$(WEB_OUT)/app.js \
	    app.css=$(WEB_OUT)/app.css icon.svg=web/icon.svg > $@

$(BIN): $(BUILD)/src/cli/main.o $(BUILD)/gen/openapi.o $(BUILD)/gen/assets.o \
        $(LIB_OBJ)
	$(CC) $(ALL_LDFLAGS) $^ $(LIBS) -o $@

# The tests find the binary, the examples and the contract log these ways.
$(BUILD)/tests/%.o: ALL_CFLAGS += -DPOTHOLED_BIN='"$(abspath $(BIN))"' \
                                  -DPOTHOLED_SRCDIR='"$(CURDIR)"' \
                                  -DPOTHOLED_CONTRACT_LOG='"$(CONTRACT_LOG)"'

$(CONTRACT_BIN): $(BUILD)/tests/contract/test_contract.o
	$(CC) $(ALL_LDFLAGS) $^ -lcriterion -o $@

# The pinned Node tools of tools/ (redocly, ajv), installed into the tree.
$(NODE_TOOLS): tools/package.json tools/package-lock.json
	cd tools && npm ci --no-audit --no-fund --loglevel=error
	@touch $@

$(BUILD)/tests/%.o: ALL_CFLAGS += -Itests/common

define test_binary
$(BUILD)/potholed-$(1): $(patsubst %.c,$(BUILD)/%.o,$(TEST_SRC_$(1)) \
                        $(TEST_COMMON)) $(LIB_OBJ)
	$$(CC) $$(ALL_LDFLAGS) $$^ -lcriterion -lcurl -ljansson $$(LIBS) -o $$@
endef
$(foreach k,$(TEST_KINDS),$(eval $(call test_binary,$(k))))

$(BENCH_BIN): $(BUILD)/bench/bench.o $(BUILD)/tests/oracle/oracle.o \
              $(BUILD)/tests/oracle/bridge_oracle.o $(LIB_OBJ)
	$(CC) $(ALL_LDFLAGS) $^ $(LIBS) -o $@

# The bare libmicrohttpd server the daemon is measured against.
BARE_BIN := $(BUILD)/potholed-bare
$(BARE_BIN): $(BUILD)/bench/bare.o $(BUILD)/src/server/acceptor.o
	$(CC) $(ALL_LDFLAGS) $^ -lmicrohttpd -lpthread -o $@

# `make test`: install what is missing, build, run every test.  The paper
# check of ../shared runs first so that Criterion's summary ends the output.
test: deps
	@$(MAKE) --no-print-directory check

deps:
	@sh scripts/install-deps.sh

check: $(BIN) $(TEST_BINS) $(CONTRACT_BIN) $(NODE_TOOLS)
	@python3 scripts/gen-dtoa-tables.py | cmp -s - src/json/dtoa-tables.h || { \
	    echo "src/json/dtoa-tables.h differs from what" \
	         "scripts/gen-dtoa-tables.py prints"; exit 1; }
	@if [ -f $(SHARED_CHECK) ]; then \
	    python3 $(SHARED_CHECK) $(BIN) || exit 1; \
	else \
	    echo "note: $(SHARED_CHECK) not found; the paper values are still" \
	         "checked by the Criterion suite (tests/data/paper.json)"; \
	fi
	@rm -f $(CONTRACT_LOG)
	@for t in $(TEST_BINS); do \
	    echo "== $$t"; \
	    POTHOLED_CONTRACT_LOG=$(CONTRACT_LOG) $$t --jobs=2 || exit 1; \
	done
	@echo "== $(CONTRACT_BIN)"
	@$(CONTRACT_BIN)

# `make run`: the daemon on its defaults (127.0.0.1:8080); Ctrl-C drains.
run: deps
	@$(MAKE) --no-print-directory $(BIN)
	$(BIN) serve

bench: deps
	@$(MAKE) --no-print-directory $(BIN) $(BENCH_BIN) $(BARE_BIN)
	$(BENCH_BIN)
	sh bench/http-bench.sh $(BUILD)

# --- reliability: valgrind and soak (docs/testing.md) ----------------
# `make test-valgrind`: the Criterion binary under memcheck, and with it
# every daemon and `potholed compute` it starts (--trace-children: those
# are ours; promtool, sh and node are not and run natively).  Every
# process logs to build/valgrind/PID.log; scripts/valgrind-report.sh fails
# the target on any memory error or definite or indirect leak in any of
# them.  POTHOLED_TEST_SLOW scales the tests' time limits.  Two exceptions,
# both still run by `make test` and the sanitizer build:
# - cli::out_of_memory_is_a_500 runs `compute` under RLIMIT_AS, which
#   valgrind itself cannot start under;
# - chaos/* and overload/answers_held_for_non_readers_stay_within_the_bound
#   assert the daemon's resident memory, which memcheck's shadow memory
#   multiplies;
# - the 20 million dtoa round trips are 200 000 here (DTOA_ROUNDTRIPS).
.PHONY: test-valgrind soak
VALGRIND_LOG := $(abspath $(BUILD))/valgrind
VALGRIND_SLOW ?= 10
VALGRIND := valgrind --tool=memcheck --trace-children=yes \
            --trace-children-skip='*/promtool,*/sh,*/node' \
            --leak-check=full --show-leak-kinds=definite,indirect \
            --errors-for-leak-kinds=definite,indirect --error-exitcode=99 \
            --suppressions=$(CURDIR)/tests/valgrind.supp \
            --log-file=$(VALGRIND_LOG)/%p.log

test-valgrind: deps
	@$(MAKE) --no-print-directory $(BIN) $(TEST_BINS)
	@rm -rf $(VALGRIND_LOG) && mkdir -p $(VALGRIND_LOG)
	@rm -f $(CONTRACT_LOG)
	@status=0; \
	for t in $(TEST_BINS); do \
	    POTHOLED_TEST_SLOW=$(VALGRIND_SLOW) DTOA_ROUNDTRIPS=200000 \
	    POTHOLED_CONTRACT_LOG=$(CONTRACT_LOG) \
	        $(VALGRIND) $$t --jobs=2 \
	        --filter '!(cli/out_of_memory_is_a_500|chaos/*|overload/answers_held_for_non_readers_stay_within_the_bound)' \
	        || status=1; \
	done; \
	sh scripts/valgrind-report.sh $(VALGRIND_LOG) || status=1; \
	exit $$status

# `make soak`: the daemon under wrk for SOAK_SECONDS, then SIGTERM under
# load (bench/soak.sh prints the figures and fails on any violation).
SOAK_SECONDS ?= 60
soak: deps
	@$(MAKE) --no-print-directory $(BIN)
	SOAK_SECONDS=$(SOAK_SECONDS) nice -n 10 sh bench/soak.sh $(BUILD)

# The container image and the Kubernetes manifests (docs/operations.md).  Their packages are a group of their own in install-deps.sh,
# installed by these targets only, so `make test` does not need them.
# `make image`: the image with podman or docker, whichever is installed
# (podman, from the image group, when there is neither).
image:
	@command -v podman >/dev/null 2>&1 || docker info >/dev/null 2>&1 || \
	    sh scripts/install-deps.sh image
	bash scripts/image.sh build

# `make image-test`: builds the image as it can be built here, runs the
# daemon from it and checks it (scripts/image.sh, tests/image/check.py).
image-test: deps
	@sh scripts/install-deps.sh image
	@$(MAKE) --no-print-directory $(BIN)
	bash scripts/image.sh test

# `make deploy-check`: yamllint, then deploy/ rendered with kustomize and
# validated against the Kubernetes schemas and the deployment's
# requirements (tools/deploy-check.mjs), all offline.
deploy-check: deps
	@sh scripts/install-deps.sh deploy
	@$(MAKE) --no-print-directory $(BIN) $(NODE_TOOLS)
	yamllint --strict deploy/
	node tools/deploy-check.mjs --selftest --potholed $(BIN) \
	    deploy/base deploy/overlays/example

# `make fuzz`: the libFuzzer targets of tests/fuzz/ (docs/testing.md, "Fuzzing"),
# built with clang-14 and ASan+UBSan in build/fuzz/ by a sub-make, then
# each run for FUZZ_SECONDS, or to FUZZ_RUNS executions when that is set,
# on its seeds (read only) and its dictionary.  What libFuzzer finds new
# goes to build/fuzz/corpus/, which the next run starts from with the
# seeds; a crash, leak or timeout goes to build/fuzz/artifacts/, and the
# target exits non-zero.  `make fuzz-ci` is the short run meant for CI
# (20 s a target).  FUZZ_TARGETS=fuzz_http runs one target only.
FUZZ_SECONDS ?= 60
FUZZ_RUNS    ?=
FUZZ_TARGETS := fuzz_document fuzz_http
FUZZ_BUILD   := build/fuzz
FUZZ_SAN     := -fsanitize=address,undefined -fno-sanitize-recover=all \
                -fno-omit-frame-pointer
# -timeout: one input costs milliseconds (small engine limits); 10 s is a
# hang.  fuzz_http's access log goes to stderr: -close_fd_mask=2 hides it,
# sanitizer reports still print.
FUZZ_FLAGS   := -timeout=10 -rss_limit_mb=2048 -max_len=8192 \
                -dict=tests/fuzz/potholed.dict -print_final_stats=1
FUZZ_FLAGS_fuzz_http := -close_fd_mask=2
FUZZ_STOP    = $(if $(FUZZ_RUNS),-runs=$(FUZZ_RUNS),-max_total_time=$(FUZZ_SECONDS))
FUZZ_UNTIL   = $(if $(FUZZ_RUNS),to $(FUZZ_RUNS) executions,for $(FUZZ_SECONDS) s)
# ASan's quarantine of freed memory, 256 MB by default, is what made the
# targets' RSS reach 500 MB, and recycling memory that long out of the
# cache cost fuzz_http a third of its time.  32 MB still holds the memory
# freed by the last few hundred inputs.  Set in ASAN_OPTIONS, it wins.
FUZZ_ASAN_OPTIONS ?= quarantine_size_mb=32

.PHONY: fuzz fuzz-build fuzz-ci

fuzz: fuzz-build
	@mkdir -p $(FUZZ_BUILD)/artifacts
	@for t in $(FUZZ_TARGETS); do \
	    mkdir -p $(FUZZ_BUILD)/corpus/$$t; \
	    echo "fuzz: $$t $(FUZZ_UNTIL)"; \
	    ASAN_OPTIONS="$(FUZZ_ASAN_OPTIONS)$${ASAN_OPTIONS:+:$$ASAN_OPTIONS}" \
	    nice -n 10 $(FUZZ_BUILD)/$$t $(FUZZ_FLAGS) \
	        $$( [ $$t = fuzz_http ] && echo "$(FUZZ_FLAGS_fuzz_http)" ) \
	        $(FUZZ_STOP) \
	        -artifact_prefix=$(FUZZ_BUILD)/artifacts/$$t- \
	        $(FUZZ_BUILD)/corpus/$$t tests/fuzz/corpus/$$t || exit 1; \
	done

fuzz-ci:
	@$(MAKE) --no-print-directory fuzz FUZZ_SECONDS=20 FUZZ_RUNS=

# clang, unlike gcc, flags the vsnprintf of a va_list logger as a
# non-literal format: that warning is off for this build only.
fuzz-build:
	@sh scripts/install-deps.sh fuzz
	@$(MAKE) --no-print-directory BUILD=$(FUZZ_BUILD) CC=clang-14 \
	    SANFLAGS="$(FUZZ_SAN) -fsanitize=fuzzer-no-link" \
	    CFLAGS="-Wno-unknown-warning-option -Wno-format-nonliteral $(CFLAGS)" \
	    $(FUZZ_TARGETS:%=$(FUZZ_BUILD)/%)

# The fuzz binaries (only ever built with BUILD=$(FUZZ_BUILD), above).
$(BUILD)/fuzz_%: $(BUILD)/tests/fuzz/fuzz_%.o $(LIB_OBJ)
	$(CC) $(ALL_LDFLAGS) -fsanitize=fuzzer $^ -ljansson $(LIBS) -o $@

.SECONDARY: $(FUZZ_TARGETS:%=$(BUILD)/tests/fuzz/%.o)
-include $(FUZZ_TARGETS:%=$(BUILD)/tests/fuzz/%.d)

# One formatter (.clang-format) over every C file of ours; format-check
# fails on the first file that differs, and CI runs it.
FORMAT_FILES = $(shell git ls-files '*.c' '*.h' 2>/dev/null | \
                 grep -v '^src/json/dtoa-tables.h$$')

.PHONY: format-check
format:
	@sh scripts/install-deps.sh format
	clang-format -i $(FORMAT_FILES)

format-check:
	@sh scripts/install-deps.sh format
	@clang-format --dry-run -Werror $(FORMAT_FILES) && \
	    echo "format-check: $(words $(FORMAT_FILES)) files as .clang-format says"

clean:
	rm -rf build

-include $(LIB_OBJ:.o=.d) $(TEST_OBJ:.o=.d) $(BUILD)/src/cli/main.d \
         $(BUILD)/tests/contract/test_contract.d \
         $(BUILD)/bench/bench.d $(BUILD)/bench/bare.d
