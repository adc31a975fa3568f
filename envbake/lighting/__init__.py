"""The lighting math: BRDF terms, colour, spherical harmonics and irradiance, the GGX specular
prefilter, the split-sum LUT, and the shader code that evaluates them. Kernels take arrays
and never touch files."""
