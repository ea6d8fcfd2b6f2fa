# Debian packages (debian/): make deb builds libfpgray1, libfpgray-dev,
# fpgray-dkms and fpgray-tools into $(BUILD)/deb, lintian-clean;
# make test-deb installs them, builds and runs an outside program against
# /usr, builds the module with DKMS for the guest's kernel and runs the
# driver's basic tests with it in a guest, and purges the packages again.
DEB_OUT   := $(BUILD)/deb
DEB_INPUT := $(shell git ls-files -co --exclude-standard 2>/dev/null | grep -v '^build/')

.PHONY: deb test-deb
deb: $(DEB_OUT)/stamp

$(DEB_OUT)/stamp: $(wildcard $(DEB_INPUT))
	@scripts/setup-deps.sh host
	@scripts/setup-deps.sh deb
	scripts/build-debs.sh $(DEB_OUT) $(JOBS)
	touch $@

test-deb: deb vm-prepare
	tests/deb/test-debs.sh $(BUILD) $(DEB_OUT)

TEST_STAGES += test-deb

# make demo and README's examples in a copy of the checkout with nothing
# beside it (no ../shared)
.PHONY: test-bare-clone
test-bare-clone: deps
	tests/demo/bare-clone.sh $(BUILD) $(JOBS)

TEST_STAGES += test-bare-clone
