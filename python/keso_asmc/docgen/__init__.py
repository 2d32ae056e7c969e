"""The generated text of the repository's pages: one block type, one writer (`blocks`), and the
command that renders the docs' numbers of the main job (`python -m keso_asmc.docgen`)."""
from .blocks import Block, MissingMarkers, Phrase, apply, current, main, path, render, replace

__all__ = ["Block", "MissingMarkers", "Phrase", "apply", "current", "main", "path", "render", "replace"]
