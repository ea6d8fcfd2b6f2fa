/* SPDX-License-Identifier: MIT */
/*
 * The optional functions as standalone operations (thesis 4.7.2: TRAV =
 * kdinnernode, INTERTRI = kdintersecttri, INTERS = kdintersectsp). Each
 * turns one input unit into one output unit and returns nonzero if the unit
 * was malformed (the answer is then a well-defined "no result").
 */
#ifndef FPGRAY_FUNCTIONS_H
#define FPGRAY_FUNCTIONS_H

#include "fpgray/hw.h"

#ifdef __cplusplus
extern "C" {
#endif

int fpg_fn_trav(const struct fpg_block *in, struct fpg_block *out);
int fpg_fn_intertri(const struct fpg_block *in, struct fpg_block *out,
		    int with_barycentrics);
int fpg_fn_inters(const struct fpg_block *in, struct fpg_block *out);

#ifdef __cplusplus
}
#endif

#endif /* FPGRAY_FUNCTIONS_H */
