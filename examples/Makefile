# Bake every environment in data_synthetic/ into out/<name>/ with envbake.
#   make -j2                       bake what is missing or older than its input
#   make ENVBAKE_FLAGS="--size 64" smaller bakes
# Each probe's target is its manifest.json, which envbake writes last: a probe whose input is
# touched is baked again, the others are left alone.
ENVBAKE ?= envbake
ENVBAKE_FLAGS ?=
SRC := ../data_synthetic
OUT := out

INPUTS := $(wildcard $(SRC)/*.exr $(SRC)/*.hdr)
MANIFESTS := $(patsubst $(SRC)/%,$(OUT)/%/manifest.json,$(basename $(INPUTS)))

.PHONY: all clean
all: $(MANIFESTS)

# --threads 1: make -jN runs N bakes at once; one thread each does not oversubscribe
$(OUT)/%/manifest.json: $(SRC)/%.exr
	$(ENVBAKE) --threads 1 bake $< -o $(OUT)/$* $(ENVBAKE_FLAGS)

$(OUT)/%/manifest.json: $(SRC)/%.hdr
	$(ENVBAKE) --threads 1 bake $< -o $(OUT)/$* $(ENVBAKE_FLAGS)

clean:
	rm -rf $(OUT)
