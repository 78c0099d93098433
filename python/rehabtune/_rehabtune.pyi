"""Type stubs of the extension module rehabtune._rehabtune (see rehabtune/_api.py for the
documented Python API over it)."""

from os import PathLike
from typing import Any, Callable, Optional, Union

_Progress = Optional[Callable[[int, Optional[int], Optional[float]], Any]]

__version__: str
#: Configurations the CPU runs in one SIMD lockstep (8 with AVX-512, 4 with AVX2).
lane_width: int

class RefusedError(ValueError):
    """Bad input, refused before anything runs; the command line's message."""

class RustPanic(RuntimeError):
    """The Rust code panicked; the work was abandoned."""

def system_names() -> list[str]: ...
def config(
    system: str,
    preset: Optional[str] = None,
    sets: list[str] = ...,
    config_file: Optional[Union[str, PathLike[str]]] = None,
) -> dict[str, Any]: ...
def simulate(
    system: str,
    preset: Optional[str] = None,
    sets: list[str] = ...,
    config_file: Optional[Union[str, PathLike[str]]] = None,
    record: bool = True,
) -> tuple[dict[str, Any], dict[str, dict[str, Any]]]: ...
def simulate_batch(
    system: str,
    points: list[list[str]],
    preset: Optional[str] = None,
    config_file: Optional[Union[str, PathLike[str]]] = None,
    threads: Optional[int] = None,
    lanes: Optional[int] = None,
) -> list[dict[str, Any]]: ...
def panic_for_test() -> None: ...

class Study:
    def __init__(self, text: str, path: Union[str, PathLike[str]]) -> None: ...
    @property
    def text(self) -> str: ...
    @property
    def path(self) -> str: ...
    @property
    def system(self) -> str: ...
    @property
    def hash(self) -> str: ...
    def space(self) -> dict[str, Any]: ...
    def evaluate(
        self, sets: list[str], threads: int = 1, lanes: Optional[int] = None
    ) -> dict[str, Any]: ...
    def evaluate_batch(
        self,
        points: list[list[str]],
        threads: Optional[int] = None,
        lanes: Optional[int] = None,
        progress: _Progress = None,
    ) -> list[dict[str, Any]]: ...
    def run(
        self,
        out: Union[str, PathLike[str]],
        threads: Optional[int] = None,
        lanes: Optional[int] = None,
        resume: bool = False,
        shard: Optional[str] = None,
        polish: Optional[int] = None,
        plots: bool = True,
        sensitivity: bool = True,
        progress: _Progress = None,
    ) -> dict[str, Any]: ...
