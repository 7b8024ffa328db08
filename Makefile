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
LIBS    := -lmicrohttpd -ljansson -llapacke -llapack -lblas -lcrypto -lm \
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

ALL_CFLAGS  = $(CSTD) $(WARN) $(OPT) $(SANFLAGS) -Iinclude -MMD -MP $(CFLAGS)
ALL_LDFLAGS = $(SANFLAGS) $(LDFLAGS)

# The engine and codec, shared by the binary, the tests and the benchmark.
LIB_SRC := src/error.c src/vehicle.c src/modal.c src/damping.c src/simulate.c \
           src/irregularity.c \
           src/coefficients.c src/hash.c src/codec.c src/jsonread.c src/dtoa.c src/engine.c \
           src/config.c src/cache.c src/metrics.c src/service.c \
           src/routes.c src/http.c src/logsink.c $(wildcard src/handlers/*.c)
LIB_OBJ := $(LIB_SRC:%.c=$(BUILD)/%.o)

BIN      := $(BUILD)/potholed
TEST_SRC := $(wildcard tests/unit/*.c) $(wildcard tests/integration/*.c) \
            tests/oracle/oracle.c
TEST_OBJ := $(TEST_SRC:%.c=$(BUILD)/%.o)
TEST_BIN := $(BUILD)/potholed-tests
BENCH_BIN := $(BUILD)/potholed-bench
# The contract suite runs last, on what the main suite recorded.
CONTRACT_BIN := $(BUILD)/potholed-contract-tests
CONTRACT_LOG := $(abspath $(BUILD))/contract.jsonl
NODE_TOOLS := tools/node_modules/.installed

SHARED_CHECK := ../shared/check-paper.py

.PHONY: all test check deps bench format clean run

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

$(BIN): $(BUILD)/src/main.o $(BUILD)/gen/openapi.o $(LIB_OBJ)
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

$(TEST_BIN): $(TEST_OBJ) $(LIB_OBJ)
	$(CC) $(ALL_LDFLAGS) $^ -lcriterion -lcurl $(LIBS) -o $@

$(BENCH_BIN): $(BUILD)/bench/bench.o $(BUILD)/tests/oracle/oracle.o $(LIB_OBJ)
	$(CC) $(ALL_LDFLAGS) $^ $(LIBS) -o $@

# The bare libmicrohttpd server the daemon is measured against.
BARE_BIN := $(BUILD)/potholed-bare
$(BARE_BIN): $(BUILD)/bench/bare.o
	$(CC) $(ALL_LDFLAGS) $^ -lmicrohttpd -o $@

# `make test`: install what is missing, build, run every test.  The paper
# check of ../shared runs first so that Criterion's summary ends the output.
test: deps
	@$(MAKE) --no-print-directory check

deps:
	@sh scripts/install-deps.sh

check: $(BIN) $(TEST_BIN) $(CONTRACT_BIN) $(NODE_TOOLS)
	@if [ -f $(SHARED_CHECK) ]; then \
	    python3 $(SHARED_CHECK) $(BIN) || exit 1; \
	else \
	    echo "note: $(SHARED_CHECK) not found; the paper values are still" \
	         "checked by the Criterion suite (tests/data/paper.json)"; \
	fi
	@rm -f $(CONTRACT_LOG)
	POTHOLED_CONTRACT_LOG=$(CONTRACT_LOG) $(TEST_BIN) --jobs=2
	$(CONTRACT_BIN)

# `make run`: the daemon on its defaults (127.0.0.1:8080); Ctrl-C drains.
run: deps
	@$(MAKE) --no-print-directory $(BIN)
	$(BIN) serve

bench: deps
	@$(MAKE) --no-print-directory $(BIN) $(BENCH_BIN) $(BARE_BIN)
	$(BENCH_BIN)
	sh bench/http-bench.sh $(BUILD)

format:
	clang-format -i src/*.c include/potholed/*.h tests/*/*.c tests/*/*.h \
	    bench/*.c

clean:
	rm -rf build

-include $(LIB_OBJ:.o=.d) $(TEST_OBJ:.o=.d) $(BUILD)/src/main.d \
         $(BUILD)/tests/contract/test_contract.d \
         $(BUILD)/bench/bench.d $(BUILD)/bench/bare.d
