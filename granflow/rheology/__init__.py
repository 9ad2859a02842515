"""The second-order non-local constitutive law (Eqs. 3-5) and its parameter functions."""

from granflow.rheology.model import second_order_stress, strain_rate_parts

__all__ = ["second_order_stress", "strain_rate_parts"]
