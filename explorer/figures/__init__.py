"""Every drawing that needs no viser: matplotlib charts and heatmaps, the sagittal figure, bone outlines,
side-panel bars, trial figures, animations, colour maps."""
