// The built-in `cornell` scene of whitted, written for POV-Ray 3.7 to compare speed (docs/speed-and-parity.md,
// "Against the CPU reference and POV-Ray"). POV-Ray is left-handed, so every z is negated. Render with, for example:
//   povray +Itests/scenes/povray/cornell.pov +O/tmp/pov.png +W512 +H512 -D +WT2 -A -GA
#version 3.7;
global_settings { assumed_gamma 1.0 max_trace_level 6 ambient_light rgb <1, 1, 1> }

camera {
  perspective
  location <0, 0, -3.9>
  look_at <0, 0, 0>
  up y
  right x * image_width / image_height
  angle 40   // square images: the horizontal angle equals whitted's vertical fov
}

light_source { <0, 0.9, 0> color rgb <1, 1, 1> }

#declare Matte = finish { ambient 0.1 diffuse 0.7 specular 0 }
#declare White = texture { pigment { rgb <0.75, 0.75, 0.75> } finish { Matte } }
#declare Red   = texture { pigment { rgb <0.75, 0.15, 0.15> } finish { Matte } }
#declare Green = texture { pigment { rgb <0.15, 0.75, 0.15> } finish { Matte } }

// Floor, ceiling, back wall (white); left (red) and right (green) walls; open front.
mesh {
  triangle { <-1, -1, 1>, <1, -1, 1>, <1, -1, -1> }
  triangle { <-1, -1, 1>, <1, -1, -1>, <-1, -1, -1> }
  triangle { <-1, 1, 1>, <1, 1, 1>, <1, 1, -1> }
  triangle { <-1, 1, 1>, <1, 1, -1>, <-1, 1, -1> }
  triangle { <-1, -1, 1>, <1, -1, 1>, <1, 1, 1> }
  triangle { <-1, -1, 1>, <1, 1, 1>, <-1, 1, 1> }
  texture { White }
}
mesh {
  triangle { <-1, -1, 1>, <-1, -1, -1>, <-1, 1, -1> }
  triangle { <-1, -1, 1>, <-1, 1, -1>, <-1, 1, 1> }
  texture { Red }
}
mesh {
  triangle { <1, -1, 1>, <1, -1, -1>, <1, 1, -1> }
  triangle { <1, -1, 1>, <1, 1, -1>, <1, 1, 1> }
  texture { Green }
}

sphere {
  <-0.45, -0.6, 0.35>, 0.4
  texture { pigment { rgb <0.75, 0.75, 0.75> }
            finish { ambient 0 diffuse 0 phong 0.5 phong_size 50 reflection { 1 } } }
}
sphere {
  <0.5, -0.6, -0.3>, 0.4
  texture { pigment { rgbf <1, 1, 1, 1> }
            finish { ambient 0 diffuse 0 phong 0.5 phong_size 50 } }
  interior { ior 1.5 }
  no_shadow
}
