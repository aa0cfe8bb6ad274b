// OpenCV baselines: in progress.
