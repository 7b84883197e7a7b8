"""The live 2D detector sidecar (mvalign-client detect): video frames in, KeypointFrames out, in
the canonical joint order. On a file it writes our keypoints CSV instead.

    detectors.py  the Detector interface and MediaPipe Pose behind it
    frames.py     a VideoFrame's pixels (raw or JPEG) as a BGR image
    files.py      a video file to keypoints.csv, with a progress bar
    live.py       subscribe to mvalign-capture, publish to mvalignd
"""
