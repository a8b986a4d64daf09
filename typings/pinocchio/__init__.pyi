# pinocchio is a compiled (Boost.Python) module that ships no type information, so pyright cannot
# see any of its names. This stub says so explicitly: every attribute is Any.
from typing import Any

def __getattr__(name: str) -> Any: ...
