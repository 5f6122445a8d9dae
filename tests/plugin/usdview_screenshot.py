# testusdview script: usdview with the Dermis delegate under Xvfb renders the stage, and a
# screenshot of its viewport is saved and checked (not blank, Dermis selected, the objects of
# the stage's red box and blue ball visible). Run by ctest (tests/plugin/CMakeLists.txt):
#   xvfb-run testusdview --testScript usdview_screenshot.py --renderer Dermis STAGE
# with DERMIS_USDVIEW_SHOT=<output png>.
import os
import time

from pxr.Usdviewq.qt import QtWidgets


def testUsdviewInputFunction(appController):
    # Let the progressive render run for a few seconds of event processing.
    for _ in range(80):
        QtWidgets.QApplication.processEvents()
        time.sleep(0.05)
    renderer = appController._stageView.GetCurrentRendererId()
    assert renderer == "HdDermisRendererPlugin", "usdview is not using Dermis: " + str(renderer)
    image = appController._usdviewApi.GrabViewportShot()
    path = os.environ["DERMIS_USDVIEW_SHOT"]
    assert image.save(path), "could not save " + path
    w, h = image.width(), image.height()
    assert w > 100 and h > 100, "viewport too small: %dx%d" % (w, h)
    reddish = bluish = 0
    colours = set()
    for y in range(0, h, 3):
        for x in range(0, w, 3):
            c = image.pixelColor(x, y)
            r, g, b = c.red(), c.green(), c.blue()
            colours.add((r // 16, g // 16, b // 16))
            if r > g + 60 and r > b + 60:
                reddish += 1
            if b > r + 60 and b > g + 30:
                bluish += 1
    print("usdview screenshot %dx%d: %d colour bins, %d red and %d blue samples"
          % (w, h, len(colours), reddish, bluish))
    assert len(colours) > 20, "the viewport is nearly uniform: nothing rendered"
    assert reddish > 20, "the red box is not visible"
    assert bluish > 20, "the blue ball is not visible"
