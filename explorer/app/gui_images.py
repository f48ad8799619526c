"""Side-panel images shown without the handle keeping its own copy of the pixels.

A viser image handle keeps the array it was given (for its `image` getter) next to the encoded PNG it
sends. Each tab's heatmap, Figure 3, bar chart and Figure 4 with its marker are the tab's own arrays:
~3 MB per tab, ~90 MB for a class of 30, for pixels nobody reads back. `show` sends the image as
viser does and keeps, in its place, one pixel broadcast to the image's shape (same shape, 3 bytes).
Shared read-only rasters (one array for every tab) gain nothing from it and are set directly.
"""

from __future__ import annotations

from explorer.app.viser_door import drop_image_pixels


def show(handle, image) -> None:
    """`handle.image = image`, the handle left holding no copy of the pixels."""
    handle.image = image
    drop_image_pixels(handle, image)
