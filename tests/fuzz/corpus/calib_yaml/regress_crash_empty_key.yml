%YAML:1.0
---
num_cameras: 2
image_size: [ 1024, 768 ]
rms: 0.
camera_rms: [ 0., 0. ]
K1: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1.1955106226212256e+03, 0., 5.1651276347147279e+02, 0.,
       1.1948212733082844e+03, 3.8628154849300097e+02, 0., 0., 1. ]
D1: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   : d
   data: [ -1.1837271782224790e-01, 7.8285698528952813e-03,
       4.3971786419446214e-04, 2.6939454029814515e-04, 0. ]
R1: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1., 0., 0., 0., 1., 0., 0., 0., 1. ]
T1: !!opencv-matrix
   rows: 3
   cols !ope