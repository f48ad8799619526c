"""explorer/app/gui_images.py: an image reaches the browser as viser sends it; the handle keeps no pixels."""


import numpy as np
import pytest
import viser

from explorer.app import gui_images
from tests.support import free_port


@pytest.fixture(scope="module")
def server():
    port = free_port()
    srv = viser.ViserServer(host="127.0.0.1", port=port, verbose=False)
    yield srv
    srv.stop()


def test_an_image_is_sent_as_viser_sends_it_and_its_pixels_not_kept(server):
    img = np.zeros((40, 60, 3), np.uint8)
    img[10:20, 5:50] = (200, 30, 30)
    a, b = server.gui.add_image(np.zeros((2, 2, 3), np.uint8), format="png"), \
        server.gui.add_image(np.zeros((2, 2, 3), np.uint8), format="png")
    a.image = img
    gui_images.show(b, img)
    assert b._data == a._data  # the same PNG to the browser
    assert b.image.shape == img.shape and b.image.base is not None and b.image.strides[:2] == (0, 0)
