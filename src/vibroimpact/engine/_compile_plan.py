"""The compile plan of :mod:`.precompile`: ``python -m vibroimpact.engine.precompile --record``."""

# ruff: noqa: E501
# fmt: off
PLAN = {
 "numba": "0.68.1",
 "recorded_with": "python -m vibroimpact.engine.precompile --record",
 "child_start": 1.965,
 "functions": [
  {
   "key": "_fs_state",
   "name": "_fs_state",
   "signature": "(Array(float64, 2, 'C', False, aligned=True), int64, bool, Array(float64, 1, 'C', False, aligned=True), int64)",
   "callees": [],
   "seconds": 0.573
  },
  {
   "key": "_start_history",
   "name": "_start_history",
   "signature": "(Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 3, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), int64, int64)",
   "callees": [],
   "seconds": 0.428
  },
  {
   "key": "_grow2",
   "name": "_grow2",
   "signature": "(Array(float64, 2, 'C', False, aligned=True),)",
   "callees": [],
   "seconds": 0.217
  },
  {
   "key": "_window_put",
   "name": "_window_put",
   "signature": "(Array(float64, 2, 'C', False, aligned=True), int64, float64, float64)",
   "callees": [],
   "seconds": 0.148
  },
  {
   "key": "_window_push",
   "name": "_window_push",
   "signature": "(Array(float64, 2, 'C', False, aligned=True), int64, float64, float64)",
   "callees": [
    "_grow2",
    "_window_put"
   ],
   "seconds": 0.046
  },
  {
   "key": "_impact_windows",
   "name": "_impact_windows",
   "signature": "(Array(float64, 2, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), float64, float64, int64, bool, float64, Array(float64, 2, 'C', False, aligned=True), float64)",
   "callees": [
    "_window_put"
   ],
   "seconds": 0.175
  },
  {
   "key": "_add_impact_jump",
   "name": "_add_impact_jump",
   "signature": "(Array(float64, 2, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), float64, float64, int64, bool, float64, Array(float64, 2, 'C', False, aligned=True), float64)",
   "callees": [
    "_grow2",
    "_impact_windows"
   ],
   "seconds": 0.065
  },
  {
   "key": "_slot_of",
   "name": "_slot_of",
   "signature": "(Array(int64, 1, 'C', False, aligned=True), int64)",
   "callees": [],
   "seconds": 0.062
  },
  {
   "key": "_constrain",
   "name": "_constrain",
   "signature": "(Array(float64, 1, 'C', False, aligned=True), int64, int64, int64, Array(float64, 3, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))",
   "callees": [],
   "seconds": 0.264
  },
  {
   "key": "_rhs",
   "name": "_rhs",
   "signature": "(Array(float64, 1, 'C', False, aligned=True), float64, Array(float64, 1, 'C', False, aligned=True), int64, Array(float64, 2, 'C', False, aligned=True), float64, float64, bool, Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 3, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))",
   "callees": [],
   "seconds": 0.788
  },
  {
   "key": "_friction",
   "name": "_friction",
   "signature": "(Array(float64, 1, 'C', False, aligned=True), int64, Array(float64, 2, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), int64, Array(int64, 1, 'C', False, aligned=True))",
   "callees": [],
   "seconds": 0.087
  },
  {
   "key": "_contact",
   "name": "_contact",
   "signature": "(Array(float64, 1, 'C', False, aligned=True), int64, Array(float64, 3, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))",
   "callees": [
    "_constrain"
   ],
   "seconds": 0.055
  },
  {
   "key": "lam_at",
   "name": "lam_at",
   "signature": "(Array(float64, 1, 'C', False, aligned=True), float64, Array(float64, 1, 'C', False, aligned=True), int64, Tuple((Array(float64, 2, 'C', False, aligned=True), float64, float64, bool, Array(float64, 3, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))), Tuple((Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 3, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))), Array(float64, 1, 'C', False, aligned=True))",
   "callees": [
    "_contact",
    "_friction",
    "_rhs"
   ],
   "seconds": 0.213
  },
  {
   "key": "_set_mask",
   "name": "_set_mask",
   "signature": "(Array(int64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), int64)",
   "callees": [
    "_slot_of"
   ],
   "seconds": 0.041
  },
  {
   "key": "_row_put",
   "name": "_row_put",
   "signature": "(Array(float64, 2, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), float64, float64, float64, float64)",
   "callees": [],
   "seconds": 0.08
  },
  {
   "key": "_row_add",
   "name": "_row_add",
   "signature": "(Array(float64, 2, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), float64, float64, float64, float64)",
   "callees": [
    "_grow2",
    "_row_put"
   ],
   "seconds": 0.132
  },
  {
   "key": "_flush",
   "name": "_flush",
   "signature": "(Array(float64, 2, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), float64)",
   "callees": [
    "_row_add"
   ],
   "seconds": 0.148
  },
  {
   "key": "_event",
   "name": "_event",
   "signature": "(Array(float64, 2, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), float64, int64, int64)",
   "callees": [
    "_flush",
    "_row_add"
   ],
   "seconds": 0.051
  },
  {
   "key": "_stick_slip",
   "name": "_stick_slip",
   "signature": "(float64, Array(float64, 1, 'C', False, aligned=True), int64, int64, Array(float64, 1, 'C', False, aligned=True), Tuple((Array(float64, 2, 'C', False, aligned=True), float64, float64, bool, Array(float64, 3, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))), Tuple((Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 3, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(bool, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))",
   "callees": [
    "_constrain",
    "_event",
    "_set_mask",
    "_slot_of",
    "lam_at"
   ],
   "seconds": 0.462
  },
  {
   "key": "_sup_error",
   "name": "_sup_error",
   "signature": "(float64, Array(float64, 1, 'C', False, aligned=True), Tuple((Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 3, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))), float64, int64, Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))",
   "callees": [],
   "seconds": 0.484
  },
  {
   "key": "_set_loop",
   "name": "_set_loop",
   "signature": "(float64, int64, Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), float64, int64, bool)",
   "callees": [
    "_event",
    "_window_push"
   ],
   "seconds": 0.243
  },
  {
   "key": "_leave",
   "name": "_leave",
   "signature": "(Array(int64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), int64)",
   "callees": [
    "_slot_of"
   ],
   "seconds": 0.034
  },
  {
   "key": "_first_slipping",
   "name": "_first_slipping",
   "signature": "(Tuple((Array(float64, 2, 'C', False, aligned=True), float64, float64, bool, Array(float64, 3, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))),)",
   "callees": [],
   "seconds": 0.144
  },
  {
   "key": "_settle_friction",
   "name": "_settle_friction",
   "signature": "(Array(float64, 1, 'C', False, aligned=True), Tuple((Array(float64, 2, 'C', False, aligned=True), float64, float64, bool, Array(float64, 3, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))), Array(bool, 1, 'C', False, aligned=True))",
   "callees": [],
   "seconds": 0.285
  },
  {
   "key": "_settle",
   "name": "_settle",
   "signature": "(float64, Array(float64, 1, 'C', False, aligned=True), int64, Tuple((Array(float64, 2, 'C', False, aligned=True), float64, float64, bool, Array(float64, 3, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))), Tuple((Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 3, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), Array(bool, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), int64)",
   "callees": [
    "_event",
    "_first_slipping",
    "_leave",
    "_set_loop",
    "_settle_friction",
    "_stick_slip",
    "_sup_error",
    "lam_at"
   ],
   "seconds": 0.415
  },
  {
   "key": "rhs",
   "name": "rhs",
   "signature": "(Array(float64, 1, 'C', False, aligned=True), float64, Array(float64, 1, 'C', False, aligned=True), int64, Tuple((Array(float64, 2, 'C', False, aligned=True), float64, float64, bool, Array(float64, 3, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))), Tuple((Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 3, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))",
   "callees": [
    "_contact",
    "_friction",
    "_rhs"
   ],
   "seconds": 0.517
  },
  {
   "key": "initial_step",
   "name": "initial_step",
   "signature": "(float64, Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), float64, float64, float64, float64, int64, Tuple((Array(float64, 2, 'C', False, aligned=True), float64, float64, bool, Array(float64, 3, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))), Tuple((Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 3, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))",
   "callees": [
    "rhs"
   ],
   "seconds": 0.481
  },
  {
   "key": "_grow_hist",
   "name": "_grow_hist",
   "signature": "(Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 3, 'C', False, aligned=True))",
   "callees": [],
   "seconds": 0.726
  },
  {
   "key": "sliver_step",
   "name": "sliver_step",
   "signature": "(float64, Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), float64, Array(float64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), float64, float64, Tuple((Array(float64, 2, 'C', False, aligned=True), float64, float64, bool, Array(float64, 3, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))), Tuple((Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 3, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))",
   "callees": [
    "rhs"
   ],
   "seconds": 0.289
  },
  {
   "key": "_rk_any",
   "name": "_rk_any",
   "signature": "(float64, Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), float64, Array(float64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Tuple((Array(float64, 2, 'C', True, aligned=True), Array(float64, 1, 'C', True, aligned=True), Array(float64, 1, 'C', True, aligned=True), Array(float64, 1, 'C', True, aligned=True), Array(float64, 1, 'C', True, aligned=True), Array(float64, 2, 'C', True, aligned=True), Array(int64, 1, 'C', True, aligned=True), Array(float64, 2, 'C', True, aligned=True))), float64, float64, Tuple((Array(float64, 2, 'C', False, aligned=True), float64, float64, bool, Array(float64, 3, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))), Tuple((Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 3, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), int64)",
   "callees": [
    "_contact",
    "_friction"
   ],
   "seconds": 2.898
  },
  {
   "key": "rk_step_dense",
   "name": "rk_step_dense",
   "signature": "(float64, Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), float64, Array(float64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Tuple((Array(float64, 2, 'C', True, aligned=True), Array(float64, 1, 'C', True, aligned=True), Array(float64, 1, 'C', True, aligned=True), Array(float64, 1, 'C', True, aligned=True), Array(float64, 1, 'C', True, aligned=True), Array(float64, 2, 'C', True, aligned=True), Array(int64, 1, 'C', True, aligned=True), Array(float64, 2, 'C', True, aligned=True))), float64, float64, Tuple((Array(float64, 2, 'C', False, aligned=True), float64, float64, bool, Array(float64, 3, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))), Tuple((Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 3, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), int64)",
   "callees": [
    "_contact",
    "_friction",
    "_rk_any"
   ],
   "seconds": 6.033
  },
  {
   "key": "_finite",
   "name": "_finite",
   "signature": "(Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True))",
   "callees": [],
   "seconds": 0.073
  },
  {
   "key": "_positive_half",
   "name": "_positive_half",
   "signature": "(Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), float64)",
   "callees": [],
   "seconds": 0.222
  },
  {
   "key": "_positive",
   "name": "_positive",
   "signature": "(Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), float64)",
   "callees": [
    "_positive_half"
   ],
   "seconds": 0.198
  },
  {
   "key": "_search_route",
   "name": "_search_route",
   "signature": "(Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))",
   "callees": [
    "_positive"
   ],
   "seconds": 0.515
  },
  {
   "key": "_eig_companion",
   "name": "_eig_companion",
   "signature": "(Array(float64, 1, 'C', False, aligned=True),)",
   "callees": [],
   "seconds": 0.568
  },
  {
   "key": "_critical_points",
   "name": "_critical_points",
   "signature": "(Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), int64)",
   "callees": [
    "_eig_companion"
   ],
   "seconds": 0.364
  },
  {
   "key": "brentq_poly",
   "name": "brentq_poly",
   "signature": "(Array(float64, 1, 'C', False, aligned=True), float64, float64, float64, float64, float64)",
   "callees": [],
   "seconds": 0.525
  },
  {
   "key": "_first_impact_w",
   "name": "_first_impact_w",
   "signature": "(Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', True, aligned=True), bool, int64, Array(bool, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))",
   "callees": [
    "_critical_points",
    "_search_route",
    "brentq_poly"
   ],
   "seconds": 0.828
  },
  {
   "key": "_event_g",
   "name": "_event_g",
   "signature": "(int64, int64, float64, float64, float64, Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Tuple((Array(float64, 2, 'C', False, aligned=True), float64, float64, bool, Array(float64, 3, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))), Tuple((Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 3, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(bool, 1, 'C', False, aligned=True))",
   "callees": [
    "_sup_error",
    "lam_at"
   ],
   "seconds": 0.381
  },
  {
   "key": "brentq_event",
   "name": "brentq_event",
   "signature": "(int64, int64, float64, float64, float64, float64, float64, float64, Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Tuple((Array(float64, 2, 'C', False, aligned=True), float64, float64, bool, Array(float64, 3, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))), Tuple((Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 3, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(bool, 1, 'C', False, aligned=True))",
   "callees": [
    "_event_g"
   ],
   "seconds": 0.42
  },
  {
   "key": "_scan",
   "name": "_scan",
   "signature": "(int64, float64, float64, Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Tuple((Array(float64, 2, 'C', False, aligned=True), float64, float64, bool, Array(float64, 3, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))), Tuple((Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 3, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(bool, 1, 'C', False, aligned=True), int64, float64, int64)",
   "callees": [
    "_event_g",
    "brentq_event"
   ],
   "seconds": 0.242
  },
  {
   "key": "_release_g",
   "name": "_release_g",
   "signature": "(float64, float64, float64, Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), float64, int64, Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Tuple((Array(float64, 2, 'C', False, aligned=True), float64, float64, bool, Array(float64, 3, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))), Tuple((Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 3, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))), Array(float64, 1, 'C', False, aligned=True))",
   "callees": [
    "lam_at"
   ],
   "seconds": 0.155
  },
  {
   "key": "brentq_release",
   "name": "brentq_release",
   "signature": "(float64, float64, float64, float64, float64, float64, Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), float64, int64, Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Tuple((Array(float64, 2, 'C', False, aligned=True), float64, float64, bool, Array(float64, 3, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))), Tuple((Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 3, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))), Array(float64, 1, 'C', False, aligned=True))",
   "callees": [
    "_release_g"
   ],
   "seconds": 0.411
  },
  {
   "key": "_first_release",
   "name": "_first_release",
   "signature": "(float64, float64, Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), int64, float64, int64, Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Tuple((Array(float64, 2, 'C', False, aligned=True), float64, float64, bool, Array(float64, 3, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))), Tuple((Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 3, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))), Array(float64, 1, 'C', False, aligned=True))",
   "callees": [
    "_release_g",
    "brentq_release"
   ],
   "seconds": 0.205
  },
  {
   "key": "_store",
   "name": "_store",
   "signature": "(Tuple((Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 3, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))), float64, float64, Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True))",
   "callees": [],
   "seconds": 0.226
  },
  {
   "key": "sliver_to_impact",
   "name": "sliver_to_impact",
   "signature": "(float64, Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), float64, float64, int64, bool, Tuple((Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))), Tuple((Array(float64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))), float64, float64, Tuple((Array(float64, 2, 'C', False, aligned=True), float64, float64, bool, Array(float64, 3, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))), Tuple((Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 3, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))), Array(int64, 1, 'C', False, aligned=True))",
   "callees": [
    "_finite",
    "_store",
    "sliver_step"
   ],
   "seconds": 0.21
  },
  {
   "key": "brentq_gap",
   "name": "brentq_gap",
   "signature": "(float64, float64, float64, float64, float64, Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), int64, float64, float64, Array(float64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Tuple((Array(float64, 2, 'C', True, aligned=True), Array(float64, 1, 'C', True, aligned=True), Array(float64, 1, 'C', True, aligned=True), Array(float64, 1, 'C', True, aligned=True), Array(float64, 1, 'C', True, aligned=True), Array(float64, 2, 'C', True, aligned=True), Array(int64, 1, 'C', True, aligned=True), Array(float64, 2, 'C', True, aligned=True))), UniTuple(float64, 2), Tuple((Array(float64, 2, 'C', False, aligned=True), float64, float64, bool, Array(float64, 3, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))), Tuple((Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 3, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))",
   "callees": [
    "_rk_any"
   ],
   "seconds": 0.355
  },
  {
   "key": "refine_impact",
   "name": "refine_impact",
   "signature": "(float64, Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), float64, int64, float64, float64, float64, Array(float64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Tuple((Array(float64, 2, 'C', True, aligned=True), Array(float64, 1, 'C', True, aligned=True), Array(float64, 1, 'C', True, aligned=True), Array(float64, 1, 'C', True, aligned=True), Array(float64, 1, 'C', True, aligned=True), Array(float64, 2, 'C', True, aligned=True), Array(int64, 1, 'C', True, aligned=True), Array(float64, 2, 'C', True, aligned=True))), float64, float64, Tuple((Array(float64, 2, 'C', False, aligned=True), float64, float64, bool, Array(float64, 3, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))), Tuple((Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 3, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), int64)",
   "callees": [
    "_rk_any",
    "brentq_gap"
   ],
   "seconds": 0.494
  },
  {
   "key": "step_to_event",
   "name": "step_to_event",
   "signature": "(float64, Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), float64, int64, float64, int64, bool, Tuple((Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))), Tuple((Array(float64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))), Tuple((Array(float64, 2, 'C', True, aligned=True), Array(float64, 1, 'C', True, aligned=True), Array(float64, 1, 'C', True, aligned=True), Array(float64, 1, 'C', True, aligned=True), Array(float64, 1, 'C', True, aligned=True), Array(float64, 2, 'C', True, aligned=True), Array(int64, 1, 'C', True, aligned=True), Array(float64, 2, 'C', True, aligned=True))), Tuple((float64, float64, float64, float64, int64, int64, float64, float64, float64, float64, float64, int64, bool, int64, int64, Array(float64, 2, 'C', False, aligned=True))), Tuple((Array(float64, 2, 'C', False, aligned=True), float64, float64, bool, Array(float64, 3, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))), Tuple((Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 3, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))), Array(int64, 1, 'C', False, aligned=True))",
   "callees": [
    "_finite",
    "_rk_any",
    "_store",
    "refine_impact"
   ],
   "seconds": 0.239
  },
  {
   "key": "_update_supervisor",
   "name": "_update_supervisor",
   "signature": "(Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Tuple((Array(float64, 2, 'C', False, aligned=True), float64, float64, bool, Array(float64, 3, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))), Tuple((Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 3, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(bool, 1, 'C', False, aligned=True))",
   "callees": [
    "_sup_error",
    "brentq_event"
   ],
   "seconds": 0.238
  },
  {
   "key": "_event_put#0",
   "name": "_event_put",
   "signature": "(Array(float64, 2, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), float64, int64, int64, Literal[bool](True))",
   "callees": [
    "_row_put"
   ],
   "seconds": 0.06
  },
  {
   "key": "_lift",
   "name": "_lift",
   "signature": "(Array(float64, 1, 'C', False, aligned=True), Array(bool, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))",
   "callees": [],
   "seconds": 0.061
  },
  {
   "key": "_impact_law",
   "name": "_impact_law",
   "signature": "(float64, Array(float64, 1, 'C', False, aligned=True), int64, bool, Tuple((Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))), Array(float64, 2, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), float64)",
   "callees": [
    "_row_put"
   ],
   "seconds": 0.077
  },
  {
   "key": "_accum",
   "name": "_accum",
   "signature": "(float64, float64, float64, float64, float64, float64, float64)",
   "callees": [],
   "seconds": 0.048
  },
  {
   "key": "_accumulation_point",
   "name": "_accumulation_point",
   "signature": "(float64, int64, Array(float64, 2, 'C', False, aligned=True), int64, Array(float64, 2, 'C', False, aligned=True), int64, Array(float64, 1, 'C', False, aligned=True), float64, float64, float64, float64)",
   "callees": [
    "_accum"
   ],
   "seconds": 0.088
  },
  {
   "key": "_event_put#1",
   "name": "_event_put",
   "signature": "(Array(float64, 2, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), float64, int64, int64, Literal[bool](False))",
   "callees": [
    "_row_put"
   ],
   "seconds": 0.039
  },
  {
   "key": "_impact_rest",
   "name": "_impact_rest",
   "signature": "(float64, Array(float64, 1, 'C', False, aligned=True), int64, bool, float64, Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Tuple((Array(float64, 2, 'C', False, aligned=True), float64, float64, bool, Array(float64, 3, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))), Tuple((Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 3, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))), Array(float64, 1, 'C', False, aligned=True), Tuple((Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))), Array(int64, 1, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), Array(bool, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), float64, bool, float64, float64)",
   "callees": [
    "_accumulation_point",
    "_event_put#1",
    "_slot_of",
    "lam_at"
   ],
   "seconds": 0.369
  },
  {
   "key": "_jump_depth",
   "name": "_jump_depth",
   "signature": "(Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True))",
   "callees": [],
   "seconds": 0.07
  },
  {
   "key": "at_impact",
   "name": "at_impact",
   "signature": "(float64, Array(float64, 1, 'C', False, aligned=True), int64, int64, Tuple((Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))), Array(float64, 2, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(bool, 1, 'C', False, aligned=True), Tuple((Array(float64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))), Tuple((float64, float64, float64, float64, int64, int64, float64, float64, float64, float64, float64, int64, bool, int64, int64, Array(float64, 2, 'C', False, aligned=True))), Array(int64, 1, 'C', False, aligned=True), Tuple((Array(float64, 2, 'C', False, aligned=True), float64, float64, bool, Array(float64, 3, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))), Tuple((Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 3, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))))",
   "callees": [
    "_event_put#0",
    "_impact_law",
    "_impact_rest",
    "_jump_depth",
    "_lift"
   ],
   "seconds": 0.168
  },
  {
   "key": "_lift_unstuck",
   "name": "_lift_unstuck",
   "signature": "(Array(float64, 1, 'C', False, aligned=True), Array(bool, 1, 'C', False, aligned=True), Tuple((Array(float64, 2, 'C', False, aligned=True), float64, float64, bool, Array(float64, 3, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))))",
   "callees": [],
   "seconds": 0.156
  },
  {
   "key": "_slip_jumped",
   "name": "_slip_jumped",
   "signature": "(float64, Array(float64, 1, 'C', False, aligned=True), Tuple((Array(float64, 2, 'C', False, aligned=True), float64, float64, bool, Array(float64, 3, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))), Array(int64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))",
   "callees": [
    "_event",
    "_set_mask"
   ],
   "seconds": 0.151
  },
  {
   "key": "_impact",
   "name": "_impact",
   "signature": "(float64, Array(float64, 1, 'C', False, aligned=True), int64, bool, Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Tuple((Array(float64, 2, 'C', False, aligned=True), float64, float64, bool, Array(float64, 3, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))), Tuple((Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 3, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), Array(bool, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), float64, bool, float64, float64)",
   "callees": [
    "_grow2",
    "_impact_law",
    "_impact_rest",
    "_slip_jumped"
   ],
   "seconds": 0.25
  },
  {
   "key": "at_event",
   "name": "at_event",
   "signature": "(float64, Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), int64, int64, Tuple((Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))), Tuple((Array(float64, 2, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(bool, 1, 'C', False, aligned=True))), Array(float64, 2, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Tuple((Array(float64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))), Tuple((float64, float64, float64, float64, int64, int64, float64, float64, float64, float64, float64, int64, bool, int64, int64, Array(float64, 2, 'C', False, aligned=True))), float64, Array(int64, 1, 'C', False, aligned=True), Tuple((Array(float64, 2, 'C', False, aligned=True), float64, float64, bool, Array(float64, 3, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))), Tuple((Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 3, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))), Array(int64, 1, 'C', False, aligned=True))",
   "callees": [
    "_add_impact_jump",
    "_event",
    "_flush",
    "_impact",
    "_jump_depth",
    "_leave",
    "_lift",
    "_lift_unstuck",
    "_set_loop",
    "_settle",
    "_stick_slip",
    "_window_push",
    "rhs"
   ],
   "seconds": 0.61
  },
  {
   "key": "_fsal_serves",
   "name": "_fsal_serves",
   "signature": "(float64, float64, bool, Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), int64, Array(bool, 1, 'C', False, aligned=True))",
   "callees": [],
   "seconds": 0.382
  },
  {
   "key": "at_stop",
   "name": "at_stop",
   "signature": "(float64, Array(float64, 1, 'C', False, aligned=True), int64, Tuple((Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))), Tuple((Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))), Tuple((Array(float64, 2, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(bool, 1, 'C', False, aligned=True))), Array(float64, 2, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Tuple((Array(float64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))), int64, Array(int64, 1, 'C', False, aligned=True), Tuple((Array(float64, 2, 'C', False, aligned=True), float64, float64, bool, Array(float64, 3, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))), Tuple((Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 3, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))))",
   "callees": [
    "_event",
    "_leave",
    "_set_loop",
    "_settle",
    "_slip_jumped",
    "_window_push"
   ],
   "seconds": 0.566
  },
  {
   "key": "finish",
   "name": "finish",
   "signature": "(int64, int64, float64, Array(float64, 1, 'C', False, aligned=True), Tuple((Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 3, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))), int64, Tuple((Array(float64, 2, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(bool, 1, 'C', False, aligned=True))), Array(int64, 1, 'C', False, aligned=True), int64, int64)",
   "callees": [
    "_flush"
   ],
   "seconds": 0.306
  },
  {
   "key": "run",
   "name": "run",
   "signature": "(float64, float64, Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Tuple((Array(float64, 2, 'C', False, aligned=True), float64, float64, bool)), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Tuple((Array(float64, 2, 'C', True, aligned=True), Array(float64, 1, 'C', True, aligned=True), Array(float64, 1, 'C', True, aligned=True), Array(float64, 1, 'C', True, aligned=True), Array(float64, 1, 'C', True, aligned=True), Array(float64, 2, 'C', True, aligned=True), Array(int64, 1, 'C', True, aligned=True), Array(float64, 2, 'C', True, aligned=True))), Tuple((float64, float64, float64, float64, int64, int64, float64, float64, float64, float64, float64, int64, bool, int64, int64, Array(float64, 2, 'C', False, aligned=True))), bool, Array(int64, 1, 'C', False, aligned=True), Array(float64, 3, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 3, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), int64)",
   "callees": [
    "_add_impact_jump",
    "_finite",
    "_first_impact_w",
    "_first_release",
    "_flush",
    "_fs_state",
    "_fsal_serves",
    "_grow2",
    "_grow_hist",
    "_impact_windows",
    "_lift",
    "_lift_unstuck",
    "_scan",
    "_settle",
    "_start_history",
    "_stick_slip",
    "_update_supervisor",
    "_window_push",
    "at_event",
    "at_impact",
    "at_stop",
    "finish",
    "initial_step",
    "rhs",
    "rk_step_dense",
    "sliver_step",
    "sliver_to_impact",
    "step_to_event"
   ],
   "seconds": 9.085
  }
 ]
}
