"""explore: autonomous exploration with Karto-style SLAM, a D3QN-PER decision module and A*/TEB
navigation, on a Bullet-based simulator. The C++ core is `explore._core`."""
