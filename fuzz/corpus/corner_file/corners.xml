<?xml version="1.0"?>
<opencv_storage>
<image_0 type_id="opencv-matrix">
  <rows>3</rows>
  <cols>1</cols>
  <dt>"2d"</dt>
  <data>
    10. 20. 30. 40. 50. 60.</data></image_0>
</opencv_storage>
