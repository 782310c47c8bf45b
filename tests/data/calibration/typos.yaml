version: 1
metres_per_count: {left: 6.2e-05, right: 6.3e-05}
wheelbase: 0.6
noise: {k_s: 7.0e-06, k_pivot: 2.0e-06, k_drift: 8.0e-05, k_rot: 2.0e-05}
