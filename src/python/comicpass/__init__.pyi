# Type hints for comicpass (the functions' docs are in __init__.py).
import os
from typing import Any, Mapping, Sequence, Union

import numpy as np
import numpy.typing as npt

__version__: str

PathLike = Union[str, os.PathLike[str]]
Names = Union[str, Sequence[str]]
ParamValue = Union[bool, int, float, str, Sequence[float]]
HeaderValue = Union[str, int, float, Sequence[float], npt.ArrayLike]

class Error(Exception):
    """A comicpass error: the file, the problem, what was expected and
    what was found."""

class Warning(UserWarning):
    """A substitution comicpass made that was not asked for."""

def render(
    source: Union[PathLike, bytes, bytearray, memoryview],
    *,
    look: Names | None = ...,
    passes: Names | None = ...,
    params: Mapping[str, ParamValue] | None = ...,
    renderer: str | None = ...,
    aovs: Mapping[str, str] | None = ...,
    view: str | None = ...,
    output: PathLike | None = ...,
    threads: int = ...,
    frame: int = ...,
    ocio_config: str | None = ...,
    working_space: str | None = ...,
    output_space: str | None = ...,
    colorspaces: Mapping[str, str] | None = ...,
    display: str | None = ...,
    display_view: str | None = ...,
    ocio_look: str | None = ...,
) -> npt.NDArray[np.float32]: ...
def render_planes(
    planes: Mapping[str, npt.ArrayLike],
    *,
    metadata: Mapping[str, HeaderValue] | None = ...,
    name: str = ...,
    look: Names | None = ...,
    passes: Names | None = ...,
    params: Mapping[str, ParamValue] | None = ...,
    renderer: str | None = ...,
    aovs: Mapping[str, str] | None = ...,
    output: PathLike | None = ...,
    threads: int = ...,
    frame: int = ...,
    ocio_config: str | None = ...,
    working_space: str | None = ...,
    output_space: str | None = ...,
    colorspaces: Mapping[str, str] | None = ...,
    display: str | None = ...,
    display_view: str | None = ...,
    ocio_look: str | None = ...,
) -> npt.NDArray[np.float32]: ...
def list_aovs(
    path: PathLike,
    *,
    renderer: str | None = ...,
    aovs: Mapping[str, str] | None = ...,
) -> dict[str, Any]: ...
def params() -> list[dict[str, Any]]: ...
def looks() -> dict[str, dict[str, Any]]: ...
