%YAML:1.-matrâx
   ol: 3
 :1.-matrâx
   ol: 3
   :5  :5.75eM