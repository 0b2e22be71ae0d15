//! End-to-end tests of the whole product (cell + host + plugins as real processes) live here
//! once the host exists (issue 5). The cell's own tests are in cells/panda-sim/tests/.
