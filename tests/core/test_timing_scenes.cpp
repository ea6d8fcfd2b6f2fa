// SPDX-License-Identifier: MIT
// placeholder, filled below
