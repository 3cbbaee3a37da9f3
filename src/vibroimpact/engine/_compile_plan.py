"""The compile plan of :mod:`.precompile`: ``python -m vibroimpact.engine.precompile --record``."""

# ruff: noqa: E501
# fmt: off
PLAN = {
 "numba": "0.68.1",
 "recorded_with": "python -m vibroimpact.engine.precompile --record",
 "child_start": 2.616,
 "functions": [
  {
   "key": "_start_history",
   "name": "_start_history",
   "signature": "(Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 3, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), int64)",
   "callees": [],
   "seconds": 1.419
  },
  {
   "key": "_grow1",
   "name": "_grow1",
   "signature": "(Array(float64, 1, 'C', False, aligned=True),)",
   "callees": [],
   "seconds": 0.425
  },
  {
   "key": "_heap_push",
   "name": "_heap_push",
   "signature": "(Array(float64, 1, 'C', False, aligned=True), int64, float64)",
   "callees": [
    "_grow1"
   ],
   "seconds": 0.354
  },
  {
   "key": "_constrain",
   "name": "_constrain",
   "signature": "(Array(float64, 1, 'C', False, aligned=True), int64, int64, int64, Array(float64, 3, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))",
   "callees": [],
   "seconds": 0.82
  },
  {
   "key": "_contact",
   "name": "_contact",
   "signature": "(Array(float64, 1, 'C', False, aligned=True), int64, Array(float64, 3, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))",
   "callees": [
    "_constrain"
   ],
   "seconds": 0.675
  },
  {
   "key": "rhs",
   "name": "rhs",
   "signature": "(Array(float64, 1, 'C', False, aligned=True), float64, Array(float64, 1, 'C', False, aligned=True), int64, Tuple((Array(float64, 2, 'C', False, aligned=True), float64, float64, bool, Array(float64, 3, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))), Tuple((Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 3, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))",
   "callees": [
    "_contact"
   ],
   "seconds": 6.893
  },
  {
   "key": "initial_step",
   "name": "initial_step",
   "signature": "(float64, Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), float64, float64, float64, float64, int64, Tuple((Array(float64, 2, 'C', False, aligned=True), float64, float64, bool, Array(float64, 3, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))), Tuple((Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 3, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))",
   "callees": [
    "rhs"
   ],
   "seconds": 2.302
  },
  {
   "key": "rk_step",
   "name": "rk_step",
   "signature": "(float64, Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), float64, Array(float64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Tuple((Array(float64, 2, 'C', True, aligned=True), Array(float64, 1, 'C', True, aligned=True), Array(float64, 1, 'C', True, aligned=True), Array(float64, 1, 'C', True, aligned=True), Array(float64, 1, 'C', True, aligned=True), Array(float64, 2, 'C', True, aligned=True), Array(int64, 1, 'C', True, aligned=True), Array(float64, 2, 'C', True, aligned=True))), float64, float64, Tuple((Array(float64, 2, 'C', False, aligned=True), float64, float64, bool, Array(float64, 3, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))), Tuple((Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 3, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))",
   "callees": [
    "_contact"
   ],
   "seconds": 7.871
  },
  {
   "key": "dense",
   "name": "dense",
   "signature": "(float64, Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), float64, Array(float64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Tuple((Array(float64, 2, 'C', True, aligned=True), Array(float64, 1, 'C', True, aligned=True), Array(float64, 1, 'C', True, aligned=True), Array(float64, 1, 'C', True, aligned=True), Array(float64, 1, 'C', True, aligned=True), Array(float64, 2, 'C', True, aligned=True), Array(int64, 1, 'C', True, aligned=True), Array(float64, 2, 'C', True, aligned=True))), Tuple((Array(float64, 2, 'C', False, aligned=True), float64, float64, bool, Array(float64, 3, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))), Tuple((Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 3, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))",
   "callees": [
    "_contact"
   ],
   "seconds": 8.402
  },
  {
   "key": "_finite",
   "name": "_finite",
   "signature": "(Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True))",
   "callees": [],
   "seconds": 0.265
  },
  {
   "key": "_eig_companion",
   "name": "_eig_companion",
   "signature": "(Array(float64, 1, 'C', False, aligned=True),)",
   "callees": [],
   "seconds": 1.782
  },
  {
   "key": "brentq_poly",
   "name": "brentq_poly",
   "signature": "(Array(float64, 1, 'C', False, aligned=True), float64, float64, float64, float64, float64)",
   "callees": [],
   "seconds": 2.763
  },
  {
   "key": "first_impact",
   "name": "first_impact",
   "signature": "(Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', True, aligned=True), bool, int64, Array(bool, 1, 'C', False, aligned=True))",
   "callees": [
    "_eig_companion",
    "brentq_poly"
   ],
   "seconds": 3.153
  },
  {
   "key": "lam_at",
   "name": "lam_at",
   "signature": "(Array(float64, 1, 'C', False, aligned=True), float64, Array(float64, 1, 'C', False, aligned=True), int64, Tuple((Array(float64, 2, 'C', False, aligned=True), float64, float64, bool, Array(float64, 3, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))), Tuple((Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 3, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))), Array(float64, 1, 'C', False, aligned=True))",
   "callees": [
    "_contact"
   ],
   "seconds": 7.077
  },
  {
   "key": "_release_g",
   "name": "_release_g",
   "signature": "(float64, float64, float64, Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), float64, int64, Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Tuple((Array(float64, 2, 'C', False, aligned=True), float64, float64, bool, Array(float64, 3, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))), Tuple((Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 3, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))), Array(float64, 1, 'C', False, aligned=True))",
   "callees": [
    "lam_at"
   ],
   "seconds": 2.458
  },
  {
   "key": "brentq_release",
   "name": "brentq_release",
   "signature": "(float64, float64, float64, float64, float64, float64, Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), float64, int64, Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Tuple((Array(float64, 2, 'C', False, aligned=True), float64, float64, bool, Array(float64, 3, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))), Tuple((Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 3, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))), Array(float64, 1, 'C', False, aligned=True))",
   "callees": [
    "_release_g"
   ],
   "seconds": 2.763
  },
  {
   "key": "_first_release",
   "name": "_first_release",
   "signature": "(float64, float64, Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), int64, float64, int64, Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Tuple((Array(float64, 2, 'C', False, aligned=True), float64, float64, bool, Array(float64, 3, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))), Tuple((Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 3, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))), Array(float64, 1, 'C', False, aligned=True))",
   "callees": [
    "_release_g",
    "brentq_release"
   ],
   "seconds": 2.127
  },
  {
   "key": "brentq_gap",
   "name": "brentq_gap",
   "signature": "(float64, float64, float64, float64, float64, Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), int64, float64, float64, Array(float64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Tuple((Array(float64, 2, 'C', True, aligned=True), Array(float64, 1, 'C', True, aligned=True), Array(float64, 1, 'C', True, aligned=True), Array(float64, 1, 'C', True, aligned=True), Array(float64, 1, 'C', True, aligned=True), Array(float64, 2, 'C', True, aligned=True), Array(int64, 1, 'C', True, aligned=True), Array(float64, 2, 'C', True, aligned=True))), UniTuple(float64, 2), Tuple((Array(float64, 2, 'C', False, aligned=True), float64, float64, bool, Array(float64, 3, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))), Tuple((Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 3, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))",
   "callees": [
    "rk_step"
   ],
   "seconds": 2.958
  },
  {
   "key": "refine_impact",
   "name": "refine_impact",
   "signature": "(float64, Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), float64, int64, float64, float64, float64, Array(float64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Tuple((Array(float64, 2, 'C', True, aligned=True), Array(float64, 1, 'C', True, aligned=True), Array(float64, 1, 'C', True, aligned=True), Array(float64, 1, 'C', True, aligned=True), Array(float64, 1, 'C', True, aligned=True), Array(float64, 2, 'C', True, aligned=True), Array(int64, 1, 'C', True, aligned=True), Array(float64, 2, 'C', True, aligned=True))), float64, float64, Tuple((Array(float64, 2, 'C', False, aligned=True), float64, float64, bool, Array(float64, 3, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))), Tuple((Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 3, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), int64)",
   "callees": [
    "brentq_gap",
    "rk_step"
   ],
   "seconds": 4.717
  },
  {
   "key": "_grow_hist",
   "name": "_grow_hist",
   "signature": "(Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 3, 'C', False, aligned=True))",
   "callees": [],
   "seconds": 0.872
  },
  {
   "key": "_append",
   "name": "_append",
   "signature": "(Tuple((Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 3, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))), float64, float64, Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True))",
   "callees": [
    "_grow_hist"
   ],
   "seconds": 1.651
  },
  {
   "key": "step_to_event",
   "name": "step_to_event",
   "signature": "(float64, Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), float64, int64, float64, int64, Tuple((Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))), Tuple((Array(float64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))), Tuple((Array(float64, 2, 'C', True, aligned=True), Array(float64, 1, 'C', True, aligned=True), Array(float64, 1, 'C', True, aligned=True), Array(float64, 1, 'C', True, aligned=True), Array(float64, 1, 'C', True, aligned=True), Array(float64, 2, 'C', True, aligned=True), Array(int64, 1, 'C', True, aligned=True), Array(float64, 2, 'C', True, aligned=True))), Tuple((float64, float64, float64, float64, int64, int64, float64, float64, float64, float64, float64, int64, bool, int64, int64)), Tuple((Array(float64, 2, 'C', False, aligned=True), float64, float64, bool, Array(float64, 3, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))), Tuple((Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 3, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))), Array(int64, 1, 'C', False, aligned=True))",
   "callees": [
    "_append",
    "_finite",
    "dense",
    "refine_impact",
    "rk_step"
   ],
   "seconds": 6.919
  },
  {
   "key": "_grow2",
   "name": "_grow2",
   "signature": "(Array(float64, 2, 'C', False, aligned=True),)",
   "callees": [],
   "seconds": 0.473
  },
  {
   "key": "_row_add",
   "name": "_row_add",
   "signature": "(Array(float64, 2, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), float64, float64, float64, float64)",
   "callees": [
    "_grow2"
   ],
   "seconds": 0.576
  },
  {
   "key": "_flush",
   "name": "_flush",
   "signature": "(Array(float64, 2, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), float64)",
   "callees": [
    "_row_add"
   ],
   "seconds": 0.654
  },
  {
   "key": "_lift",
   "name": "_lift",
   "signature": "(Array(float64, 1, 'C', False, aligned=True), Array(bool, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))",
   "callees": [],
   "seconds": 0.438
  },
  {
   "key": "_slot_of",
   "name": "_slot_of",
   "signature": "(Array(int64, 1, 'C', False, aligned=True), int64)",
   "callees": [],
   "seconds": 0.252
  },
  {
   "key": "_leave",
   "name": "_leave",
   "signature": "(Array(int64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), int64)",
   "callees": [
    "_slot_of"
   ],
   "seconds": 0.279
  },
  {
   "key": "_event",
   "name": "_event",
   "signature": "(Array(float64, 2, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), float64, int64, int64)",
   "callees": [
    "_flush",
    "_row_add"
   ],
   "seconds": 0.564
  },
  {
   "key": "_accum",
   "name": "_accum",
   "signature": "(float64, float64, float64, float64, float64, float64, float64)",
   "callees": [],
   "seconds": 0.315
  },
  {
   "key": "_accumulation_point",
   "name": "_accumulation_point",
   "signature": "(float64, int64, Array(float64, 2, 'C', False, aligned=True), int64, Array(float64, 2, 'C', False, aligned=True), int64, Array(float64, 1, 'C', False, aligned=True), float64, float64, float64, float64)",
   "callees": [
    "_accum"
   ],
   "seconds": 0.659
  },
  {
   "key": "_impact",
   "name": "_impact",
   "signature": "(float64, Array(float64, 1, 'C', False, aligned=True), int64, bool, Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Tuple((Array(float64, 2, 'C', False, aligned=True), float64, float64, bool, Array(float64, 3, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))), Tuple((Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 3, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), Array(bool, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), float64, bool, float64, float64)",
   "callees": [
    "_accumulation_point",
    "_event",
    "_row_add",
    "_slot_of",
    "lam_at"
   ],
   "seconds": 4.584
  },
  {
   "key": "_settle",
   "name": "_settle",
   "signature": "(float64, Array(float64, 1, 'C', False, aligned=True), int64, Tuple((Array(float64, 2, 'C', False, aligned=True), float64, float64, bool, Array(float64, 3, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))), Tuple((Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 3, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), Array(bool, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))",
   "callees": [
    "_event",
    "_leave",
    "lam_at"
   ],
   "seconds": 2.297
  },
  {
   "key": "at_event",
   "name": "at_event",
   "signature": "(float64, Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), int64, int64, Tuple((Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))), Tuple((Array(float64, 2, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(bool, 1, 'C', False, aligned=True))), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Tuple((Array(float64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))), Tuple((float64, float64, float64, float64, int64, int64, float64, float64, float64, float64, float64, int64, bool, int64, int64)), Array(int64, 1, 'C', False, aligned=True), Tuple((Array(float64, 2, 'C', False, aligned=True), float64, float64, bool, Array(float64, 3, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))), Tuple((Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 3, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))), Array(int64, 1, 'C', False, aligned=True))",
   "callees": [
    "_event",
    "_flush",
    "_heap_push",
    "_impact",
    "_leave",
    "_lift",
    "_settle",
    "rhs"
   ],
   "seconds": 4.818
  },
  {
   "key": "at_stop",
   "name": "at_stop",
   "signature": "(float64, Array(float64, 1, 'C', False, aligned=True), int64, Tuple((Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))), Tuple((Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))), Tuple((Array(float64, 2, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(bool, 1, 'C', False, aligned=True))), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Tuple((Array(float64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))), int64, Array(int64, 1, 'C', False, aligned=True), Tuple((Array(float64, 2, 'C', False, aligned=True), float64, float64, bool, Array(float64, 3, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True))), Tuple((Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 3, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))))",
   "callees": [
    "_event",
    "_heap_push",
    "_leave",
    "_settle"
   ],
   "seconds": 3.454
  },
  {
   "key": "finish",
   "name": "finish",
   "signature": "(int64, int64, float64, Array(float64, 1, 'C', False, aligned=True), Tuple((Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 3, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))), int64, Tuple((Array(float64, 2, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(bool, 1, 'C', False, aligned=True))), Array(int64, 1, 'C', False, aligned=True), int64, int64)",
   "callees": [
    "_flush"
   ],
   "seconds": 2.154
  },
  {
   "key": "run",
   "name": "run",
   "signature": "(float64, float64, Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Tuple((Array(float64, 2, 'C', False, aligned=True), float64, float64, bool)), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(int64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Tuple((Array(float64, 2, 'C', True, aligned=True), Array(float64, 1, 'C', True, aligned=True), Array(float64, 1, 'C', True, aligned=True), Array(float64, 1, 'C', True, aligned=True), Array(float64, 1, 'C', True, aligned=True), Array(float64, 2, 'C', True, aligned=True), Array(int64, 1, 'C', True, aligned=True), Array(float64, 2, 'C', True, aligned=True))), Tuple((float64, float64, float64, float64, int64, int64, float64, float64, float64, float64, float64, int64, bool, int64, int64)), bool, Array(int64, 1, 'C', False, aligned=True), Array(float64, 3, 'C', False, aligned=True), Array(int64, 2, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True), Array(float64, 2, 'C', False, aligned=True), Array(float64, 3, 'C', False, aligned=True), Array(float64, 1, 'C', False, aligned=True))",
   "callees": [
    "_append",
    "_finite",
    "_first_release",
    "_flush",
    "_heap_push",
    "_lift",
    "_start_history",
    "at_event",
    "at_stop",
    "dense",
    "finish",
    "first_impact",
    "initial_step",
    "rhs",
    "rk_step",
    "step_to_event"
   ],
   "seconds": 19.722
  }
 ]
}
