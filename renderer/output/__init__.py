"""What leaves the renderer: offscreen images, PNG and animation files, and the lecture figures drawn with
pillow from the CPU reference.
"""
