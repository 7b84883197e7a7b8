"""Mocap bridges: a studio's mocap stream (LSL, ...) in, MocapFrames out to mvalignd.

Each source module reads its SDK; what they share is here: `points` (a stream's channels as 3D
points with a unit), `frames` (points to MocapFrames: joints by name, the rest as markers, frame
numbers from timestamps) and `run` (the publishing loop, its counters and its summary)."""
