# testusdview script: usdview with the Dermis delegate under Xvfb renders the stage, and a
# screenshot of its viewport is saved and checked (not blank, Dermis selected, the objects of
# the stage's red box and blue ball visible). Then usdview's own "Hydra Settings" dialog is
# opened (saved beside the screenshot) and must list Dermis's settings, a setting set there
# must read back, and usdview's dome-texture toggle must change the viewport. Run by ctest (tests/plugin/CMakeLists.txt):
#   xvfb-run testusdview --testScript usdview_screenshot.py --renderer Dermis STAGE
# with DERMIS_USDVIEW_SHOT=<output png>.
import os
import time

from pxr.Usdviewq.qt import QtWidgets


def _run_events(seconds):
    # Let the progressive render run while usdview processes its events.
    for _ in range(int(seconds / 0.05)):
        QtWidgets.QApplication.processEvents()
        time.sleep(0.05)


def _check_settings_dialog(appController, path):
    appController._moreRendererSettings()
    dialog = appController._ui.settingsMoreDialog
    dialog.show()
    _run_events(0.5)
    names = [l.text() for l in dialog.findChildren(QtWidgets.QLabel)]
    print("usdview Hydra Settings rows: " + ", ".join(names))
    for wanted in ("Samples per pixel", "Shading mode", "Seed"):
        assert any(wanted.lower() in n.lower() for n in names), \
            "usdview's settings dialog has no '%s' row: %s" % (wanted, names)
    assert dialog.grab().save(path), "could not save " + path
    dialog.reject()


def _mean_colour(image):
    total = [0, 0, 0]
    n = 0
    for y in range(0, image.height(), 4):
        for x in range(0, image.width(), 4):
            c = image.pixelColor(x, y)
            total[0] += c.red()
            total[1] += c.green()
            total[2] += c.blue()
            n += 1
    return [t / n for t in total]


def testUsdviewInputFunction(appController):
    _run_events(4.0)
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

    settings = {str(x.key): x for x in appController._stageView.GetRendererSettingsList()}
    assert "dermis:shadingMode" in settings, "usdview sees no Dermis settings: %s" % settings
    _check_settings_dialog(appController, path.replace(".png", ".settings.png"))
    # A Dermis setting set as the dialog sets it, and read back.
    appController._stageView.SetRendererSetting("dermis:maxDepth", 2)
    depth = appController._stageView.GetRendererSetting("dermis:maxDepth")
    assert depth == 2, "dermis:maxDepth did not take: %r" % (depth,)
    # usdview's own dome toggle (View menu) reaches the delegate as domeLightCameraVisibility:
    # the white dome leaves the background, so the viewport must darken.
    before = _mean_colour(image)
    appController._dataModel.viewSettings.domeLightTexturesVisible = False
    _run_events(3.0)
    after_image = appController._usdviewApi.GrabViewportShot()
    after = _mean_colour(after_image)
    print("mean colour before %s, with the dome hidden from the camera %s" % (before, after))
    assert after_image.save(path.replace(".png", ".changed.png"))
    assert sum(before) - sum(after) > 15, "the viewport did not follow the dome toggle"
