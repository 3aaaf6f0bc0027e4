<?xml version="1.0"?>
<opencv_storage>
<image_width>1280</image_width>
<image_height>720</image_height>
<K type_id="opencv-matrix">
  <rows>3</rows>
  <cols>3</cols>
  <dt>d</dt>
  <data>
    4.1e+02 0. 6.4e+02 0. 4.12e+02 3.6e+02 0. 0. 1.</data></K>
<D type_id="opencv-matrix">
  <rows>4</rows>
  <cols>1</cols>
  <dt>d</dt>
  <data>
    0.012 -0.003 0.0004 -0.00005</data></D>
</opencv_storage>
