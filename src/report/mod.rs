//! Reports over a sweep directory: Table 1, Figure 2 and the threshold check.
