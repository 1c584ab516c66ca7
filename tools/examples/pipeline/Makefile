# celhull as one step of a make-driven asset build: one rule per file, so `make -j` spreads the
# files over the cores and re-bakes only what changed. Each output is a pure function of its
# input's bytes and its options, so the same recipe maps onto Bazel, Buck or a CI matrix.
#
#   make -f tools/examples/pipeline/Makefile SRC=assets OUT=build/outlined -j4
#   make -f tools/examples/pipeline/Makefile SRC=assets OUT=build/outlined check   # CI gate
#
# make decides by time stamps; celhull decides by content. An input whose time stamp changed
# but whose bytes did not (a fresh checkout) runs the recipe, celhull finds the output's cache
# key current and writes nothing, and `touch` tells make so. A change to celhull.toml re-runs
# every recipe, and celhull re-bakes only the files whose effective options changed.

CELHULL ?= celhull
SRC     ?= assets
OUT     ?= build/outlined
# The options for every file; without one, celhull uses none (not a celhull.toml of a parent).
CONFIG  ?=
CONFIG_FLAG := $(if $(CONFIG),--config $(CONFIG),--no-config)

MODELS  := $(shell find $(SRC) -type f \( -name '*.glb' -o -name '*.gltf' -o -name '*.obj' \) | sort)
OUTPUTS := $(patsubst $(SRC)/%,$(OUT)/%,$(patsubst %.obj,%.glb,$(MODELS)))

.PHONY: all check clean
all: $(OUTPUTS)

$(OUT)/%.glb: $(SRC)/%.glb $(CONFIG)
	$(CELHULL) bake $< -o $@ -q $(CONFIG_FLAG) && touch $@

$(OUT)/%.gltf: $(SRC)/%.gltf $(CONFIG)
	$(CELHULL) bake $< -o $@ -q $(CONFIG_FLAG) && touch $@

$(OUT)/%.glb: $(SRC)/%.obj $(CONFIG)
	$(CELHULL) bake $< -o $@ -q $(CONFIG_FLAG) && touch $@

# Exit 0 when every output exists and is current for its input and options, 1 listing the rest.
check:
	$(CELHULL) check $(SRC) --out-dir $(OUT) $(CONFIG_FLAG)

clean:
	rm -rf $(OUT)
