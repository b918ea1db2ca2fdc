"""Moved to the library: the mean criterion to :mod:`fpb_env.benchmark.criterion` and the
reference bridges to :mod:`fpb_env.benchmark.reference_bridges`; the names stay importable here."""

from fpb_env.benchmark.criterion import record_score
from fpb_env.benchmark.reference_bridges import ABUTMENT_ONLY, REFERENCES_VERSION, conventional_measures, references

__all__ = ["ABUTMENT_ONLY", "REFERENCES_VERSION", "conventional_measures", "record_score", "references"]
