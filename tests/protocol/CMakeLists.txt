# Protocol core tests: filled in below.
