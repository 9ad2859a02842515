<?xml version="1.0"?>
<region_name_table>
  <version_number>0</version_number>
  <date>2026-12-14</date>
</region_name_table>
