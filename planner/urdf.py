"""Robots from URDF and back (``docs/urdf.md``): pure functions, text in, text or a document out.

A thin public face over the planner's internal modules (the msgspec way: underscore modules,
public re-exports). :func:`import_urdf` reads two S-R-S arms out of a URDF document
(:class:`ArmSpec` names each arm's links); :func:`export_urdf` writes a model document as
URDF; :func:`pose` is the 4 x 4 transform of a URDF ``origin`` (xyz m, fixed-axis rpy rad).
"""

from ._urdf import pose
from ._urdf_export import export_urdf
from ._urdf_import import ArmSpec, import_urdf

__all__ = ["ArmSpec", "export_urdf", "import_urdf", "pose"]
