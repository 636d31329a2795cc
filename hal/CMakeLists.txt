# One module per subfolder; each subfolder with a CMakeLists.txt is picked up.
kestrel_add_subfolders()
