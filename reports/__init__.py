"""Renders results into the report; never computes physics."""
