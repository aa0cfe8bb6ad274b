%YAML:1.
 -e
g
-