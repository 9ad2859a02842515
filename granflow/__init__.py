"""granflow: DEM, coarse-graining, calibration and a continuum solver for the second-order
non-local granular rheology of Kim & Kamrin (2023), doi:10.3389/fphy.2023.1092233."""

__version__ = "0.1.0"


class GranflowWarning(UserWarning):
    """Warnings raised by granflow itself (tests turn them into errors)."""


from granflow.material import Material  # noqa: E402

__all__ = ["GranflowWarning", "Material", "__version__"]
