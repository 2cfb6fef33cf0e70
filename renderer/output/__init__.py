"""What leaves the renderer: offscreen images (offscreen), image files (images), turntables and their
animation files (animation), a terminal progress bar (progress), and the lecture's curve figures drawn
with pillow from the CPU reference (figures).
"""
