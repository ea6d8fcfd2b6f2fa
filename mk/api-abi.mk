# libfpgray's ABI check (issue 14): the built libfpgray.so.1 against the ABI
# on record in api/abi/ (abigail-tools). The record is the 1.0 ABI of this
# branch: write it again with `make abi-record` only when a release is
# tagged and breaking it is intended (then the soname's major goes up).
# About a minute, cold or warm (abidw of the library, abidiff).
ABI_RECORD := api/abi/libfpgray.so.1.abi.xz

.PHONY: test-api-abi abi-record

test-api-abi: build
	@scripts/setup-deps.sh abi
	tests/install/check_abi.sh $(ABI_RECORD) $(RELEASE)

abi-record: build
	@scripts/setup-deps.sh abi
	tests/install/check_abi.sh --record $(ABI_RECORD) $(RELEASE)

TEST_STAGES += test-api-abi
