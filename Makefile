# The two commands a newcomer runs (README.md): `make demo` and `make test`.
BUILD_DIR ?= build
JOBS ?= $(shell nproc)

.PHONY: all deps build test check-install demo bench models classifier-model clean format fuzz

all: build

deps:
	bash scripts/install-deps.sh

$(BUILD_DIR)/build.ninja:
	cmake --preset release

build: deps $(BUILD_DIR)/build.ninja
	cmake --build $(BUILD_DIR) -j $(JOBS)

test: build
	ctest --test-dir $(BUILD_DIR) --output-on-failure -j $(JOBS) --timeout 600

# The installed package (docs/api.md): `cmake --install` into a temporary prefix, the installed
# binary from an empty folder, examples/stream_obstacles built against the install only. Also in
# the suite, so `make test` and CI run it (ctest install.package).
check-install: build
	bash scripts/check-install.sh $(BUILD_DIR)

demo: build
	bash scripts/demo.sh $(BUILD_DIR)

bench: build
	$(BUILD_DIR)/bin/omnistereo bench

# libFuzzer harnesses (clang, ASan + UBSan) in their own build folder; docs/reliability.md.
FUZZ_SECONDS ?= 60
FUZZ_JOBS ?= $(shell nproc)
FUZZ_BUILD_DIR ?= build-fuzz
fuzz:
	bash scripts/install-deps.sh fuzz
	bash fuzz/run.sh $(FUZZ_BUILD_DIR) $(FUZZ_SECONDS) $(FUZZ_JOBS)

# Reproduces the shipped pedestrian window detector (docs/detector.md, models/pedestrian-acf.txt):
# renders the training scenes (random seeds 1010-1259, scene generator 2; 1000-1009 are kept for
# choosing the operating point) and two held-out evaluation sets, then trains. `make demo` uses
# the shipped model and never trains.
DATASETS ?= $(BUILD_DIR)/datasets
models: build
	$(BUILD_DIR)/bin/omnistereo -q dataset pedestrians --out $(DATASETS)/pedestrians \
	  --seeds 1010:1260 --generator 2 --frames-per-seed 4 --force
	$(BUILD_DIR)/bin/omnistereo -q dataset pedestrians --out $(DATASETS)/heldout-seeds \
	  --seeds 500:510,7,13,21,42,77 --generator 2 --frames-per-seed 4 --allow-held-out \
	  --negatives-per-frame 0 --angles "" --force
	$(BUILD_DIR)/bin/omnistereo -q dataset pedestrians --out $(DATASETS)/warehouse-basic \
	  --seeds none --scenario warehouse-basic --frames-per-seed 20 --allow-held-out \
	  --negatives-per-frame 0 --angles "" --force
	$(BUILD_DIR)/bin/omnistereo train detector --data $(DATASETS)/pedestrians \
	  --out models/pedestrian-acf.json --eval $(DATASETS)/heldout-seeds \
	  --eval $(DATASETS)/warehouse-basic --force
	$(MAKE) classifier-model

# Reproduces the shipped obstacle classifier (docs/classification.md,
# models/obstacle-classifier.txt): the pipeline's obstacle images on the training scenes (random
# seeds 1000-1399, generator 2) and on the held-out seeds and built-in scenarios, then the trainer
# (at most 13600 pedestrian and 20000 other images, all the AGVs).
classifier-model: build
	$(BUILD_DIR)/bin/omnistereo -q dataset obstacles --out $(DATASETS)/obstacles \
	  --seeds 1000:1400 --frames-per-seed 4 --force
	$(BUILD_DIR)/bin/omnistereo -q dataset obstacles --out $(DATASETS)/obstacles-heldout-seeds \
	  --seeds 7,13,21,42,77,500:510 --frames-per-seed 4 --allow-held-out --force
	$(BUILD_DIR)/bin/omnistereo -q dataset obstacles --out $(DATASETS)/obstacles-heldout-scenarios \
	  --seeds none --scenario warehouse-busy --scenario occlusion --scenario warehouse-basic \
	  --frames-per-seed 8 --allow-held-out --force
	$(BUILD_DIR)/bin/omnistereo -q train classifier --data $(DATASETS)/obstacles \
	  --max-other 20000 --max-pedestrian 13600 --out models/obstacle-classifier.json \
	  --eval $(DATASETS)/obstacles-heldout-seeds --eval $(DATASETS)/obstacles-heldout-scenarios \
	  --force

format:
	find src apps bench -name '*.cpp' -o -name '*.hpp' | xargs clang-format -i

clean:
	rm -rf $(BUILD_DIR)
