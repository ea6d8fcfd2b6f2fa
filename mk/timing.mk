# The card's clock (docs/timing.md): the cycle model's speed in make bench,
# the validation against the thesis' tables on its pbrt-v3 scenes, and the
# make test stage test-timing (a timed card through QEMU and the driver).
# The model's tests are in test_core (ctest, make test's test-host and
# test-asan stages), the QEMU device's in test-qemu.
TIMING_OUT   := $(BUILD)/timing
EXPLORE      := $(RELEASE)/examples/tools/fpgray-explore
DUMP         := $(RELEASE)/examples/tools/fpgray-dump
PBRT_SCENES  := $(CURDIR)/../shared/scenes/pbrt-v3

.PHONY: bench-timing validate-timing

# make bench runs this too: the model alone (fpgray-timing-bench) and the
# whole timed card on sponza's bounce rays
bench: bench-timing
bench-timing: build
	nice -n -20 $(RELEASE)/tests/bench/fpgray-timing-bench $(BUILD)/bench
	mkdir -p $(TIMING_OUT)
	$(DUMP) --mesh $(SCENES_DIR)/sponza-dabrovic.obj --inside --size 128x128 \
	  --out $(TIMING_OUT)/sponza > /dev/null
	$(EXPLORE) --mesh $(TIMING_OUT)/sponza/mesh.bin --rays $(TIMING_OUT)/sponza/secondary.rays \
	  --designs 1I,2Is,4I,8I,8I2 --sweep 64,1024,4096 --batches 20 --stride 0 \
	  --csv $(TIMING_OUT)/sponza.csv --plot $(TIMING_OUT)/sponza.png

# Speed work on the model (never one cycle changed): the model of git
# revision TIMING_BASE against the worktree's, side by side in one process,
# the same cycles checked (tests/bench/timing-ab.sh). Not part of make bench.
TIMING_BASE ?= HEAD
.PHONY: bench-timing-ab
bench-timing-ab: build
	nice -n -20 tests/bench/timing-ab.sh $(RELEASE) $(TIMING_BASE)

# docs/timing.md's validation: bathroom and coffee-splash, camera rays at
# the thesis' resolutions and one bounce each (until pbrt-v3's own dumps
# exist), the designs of the thesis' tables, its batch protocol (5.2)
VALIDATE_DESIGNS := 1I,1Is,1ILs,1IXLs,1ILSLs,1IXLSLs,2Is,3I
validate-timing: build
	mkdir -p $(TIMING_OUT)/bathroom $(TIMING_OUT)/coffee
	$(EXPLORE) --mesh $(PBRT_SCENES)/bathroom/bathroom.pbrt --save-mesh $(TIMING_OUT)/bathroom/scene.bin
	$(EXPLORE) --mesh $(PBRT_SCENES)/coffee-splash/splash.pbrt --save-mesh $(TIMING_OUT)/coffee/scene.bin
	$(DUMP) --mesh $(TIMING_OUT)/bathroom/scene.bin --camera 0,23,30,10.2,5,0,50 --size 120x76 \
	  --out $(TIMING_OUT)/bathroom > /dev/null
	$(DUMP) --mesh $(TIMING_OUT)/coffee/scene.bin \
	  --camera " -4.082462,-26.445557,7.488438,-3.408813,-21.135092,5.562232,39.146" \
	  --size 100x80 --out $(TIMING_OUT)/coffee > /dev/null
	for s in bathroom coffee; do for k in primary secondary; do \
	  $(EXPLORE) --mesh $(TIMING_OUT)/$$s/mesh.bin --rays $(TIMING_OUT)/$$s/$$k.rays \
	    --designs $(VALIDATE_DESIGNS) --sweep 1,8,64,128,256,512,1024 --batches 100 \
	    --csv $(TIMING_OUT)/$$s-$$k.csv --plot $(TIMING_OUT)/$$s-$$k.png || exit 1; \
	done; done

# The card's clock through QEMU and the driver: a guest with a timed card
# (design=1ILs) and an untimed one; sysfs timing/ and the registers against
# the in-process card model (tests/vm/guest/70-timing-sysfs.sh). The qtest
# of design= and the timing registers runs in test-qemu.
TIMING_VM_DUMP := $(TIMING_OUT)/vm-dump
TIMING_GUEST   := $(DRIVER_KO) $(RELEASE)/tests/vm/fpgray-timing-check
.PHONY: test-timing
test-timing: driver
	rm -rf $(TIMING_VM_DUMP) && mkdir -p $(TIMING_OUT)
	$(DUMP) --mesh $(SCENES_DIR)/teapot.obj --size 32x32 --out $(TIMING_VM_DUMP) > /dev/null
	FPGRAY_VM_DIRS=$(abspath $(TIMING_VM_DUMP)) tests/vm/boot.sh $(BUILD) timing \
	  "-device fpgray,design=1ILs -device fpgray" \
	  $(G)/10-driver-load.sh tests/vm/guest/70-timing-sysfs.sh -- $(TIMING_GUEST)

TEST_STAGES += test-timing

# docs/timing.md's validation on pbrt-v3's own ray dumps (make test-pbrt
# writes them; the rays pbrt traced, in its order, as the thesis' dumps):
# the thesis' protocol (5.2) of 10,000 batches each starting one ray after
# the previous at 64 rays/batch; at 1024 every 10th of those batches (the
# same range of rays, 1/10 of the simulation). About 15 minutes a scene on
# a loaded 2-core machine.
# RENDER_THREADS=T: the dumps' rays in the order T pbrt render threads
# would have asked them (fpgray-explore --render-threads; the thesis' host
# ran pbrt's default of 16); the CSVs go to pbrt-rtT/.
PBRT_DUMPS   := $(BUILD)/pbrt/dumps/pbrt-card
PBRT_DESIGNS := 1Is,1ILs,1IXLs,2Is,1I,1ILSLs,3I
RENDER_THREADS ?= 1
PBRT_VALIDATION := $(TIMING_OUT)/pbrt$(if $(filter-out 1,$(RENDER_THREADS)),-rt$(RENDER_THREADS))
.PHONY: validate-timing-pbrt timing-pbrt-dumps
validate-timing-pbrt: build
	@for s in bathroom coffee-splash; do \
	  test -f $(PBRT_DUMPS)/$$s/intersect.rays || { echo "no $(PBRT_DUMPS)/$$s: make test-pbrt or timing-pbrt-dumps first"; exit 1; }; done
	mkdir -p $(PBRT_VALIDATION)
	for s in bathroom coffee-splash; do \
	  $(EXPLORE) --mesh $(PBRT_DUMPS)/$$s/mesh.bin --rays $(PBRT_DUMPS)/$$s/intersect.rays \
	    --render-threads $(RENDER_THREADS) \
	    --designs $(PBRT_DESIGNS) --sweep 64 --batches 10000 --stride 1 \
	    --csv $(PBRT_VALIDATION)/$$s-64.csv || exit 1; \
	  $(EXPLORE) --mesh $(PBRT_DUMPS)/$$s/mesh.bin --rays $(PBRT_DUMPS)/$$s/intersect.rays \
	    --render-threads $(RENDER_THREADS) \
	    --designs $(PBRT_DESIGNS) --sweep 1024 --batches 1000 --stride 10 \
	    --csv $(PBRT_VALIDATION)/$$s-1024.csv || exit 1; \
	done
	scripts/timing-vs-thesis.py $(PBRT_VALIDATION) | tee $(PBRT_VALIDATION)/vs-thesis.md

# Only the two dumps validate-timing-pbrt reads, as make test-pbrt writes
# them (pbrt-card with pbrt's own kdtree, the thesis' settings, one thread),
# without the rest of test-pbrt: about 2 minutes.
TIMING_PBRT_WORK := $(abspath $(TIMING_OUT))/pbrt-scenes
timing-pbrt-dumps: pbrt
	for s in "bathroom bathroom/bathroom.pbrt 120x76 1 -" \
	         "coffee-splash coffee-splash/splash.pbrt 100x80 2 path"; do \
	  set -- $$s; dir=$(TIMING_PBRT_WORK)/$$1; dump=$(abspath $(PBRT_DUMPS))/$$1; \
	  rm -rf $$dir $$dump && mkdir -p $$dir $$dump || exit 1; \
	  integ=; [ "$$5" = - ] || integ="--integrator $$5"; \
	  examples/pbrt-v3/make-scene-variant.py --scene $(PBRT_SCENES)/$$2 --out $$dir \
	    --size $$3 --spp $$4 $$integ --name dump --image $$dir/kdtree.pfm --accel fpgray \
	    --accel-param "\"string dump\" \"$$dump\"" || exit 1; \
	  $(BUILD)/pbrt/bin/pbrt-card --nthreads 1 $$dir/dump.pbrt > $$dir/dump.log 2>&1 || \
	    { tail -n 5 $$dir/dump.log; exit 1; }; \
	done
